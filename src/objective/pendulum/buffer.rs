//! The replay buffer: a ring of (s, a, r, s′) rows, batches drawn with replacement.

use rand::Rng;
use rand::RngExt;

use super::nets::OBS;

/// One stored transition: s (3), a, r, s′ (3).
const ROW: usize = 2 * OBS + 2;

/// A minibatch, laid out as the networks read it: feature-major (observation component c of
/// sample r at `c * rows + r`), f32.
#[derive(Debug, Clone)]
pub struct Batch {
    pub obs: Vec<f32>,
    pub action: Vec<f32>,
    pub reward: Vec<f32>,
    pub next_obs: Vec<f32>,
}

impl Batch {
    pub fn new(rows: usize) -> Batch {
        Batch {
            obs: vec![0.0; rows * OBS],
            action: vec![0.0; rows],
            reward: vec![0.0; rows],
            next_obs: vec![0.0; rows * OBS],
        }
    }

    pub fn rows(&self) -> usize {
        self.action.len()
    }
}

/// Capacity-bounded ring buffer; stored in f32 because the tutorial casts every batch to
/// float32 before use (rounding at storage or at sampling gives the same numbers).
#[derive(Debug, Clone)]
pub struct Replay {
    data: Vec<f32>,
    capacity: usize,
    count: usize,
}

impl Replay {
    pub fn new(capacity: usize) -> Replay {
        assert!(capacity > 0, "a replay buffer needs room");
        Replay {
            data: vec![0.0; capacity * ROW],
            capacity,
            count: 0,
        }
    }

    /// Number of transitions held.
    pub fn len(&self) -> usize {
        self.count.min(self.capacity)
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Writes at `count mod capacity`, overwriting the oldest once full.
    pub fn record(&mut self, obs: &[f32; OBS], action: f64, reward: f64, next: &[f32; OBS]) {
        let i = self.count % self.capacity;
        let row = &mut self.data[i * ROW..(i + 1) * ROW];
        row[..OBS].copy_from_slice(obs);
        row[OBS] = action as f32;
        row[OBS + 1] = reward as f32;
        row[OBS + 2..].copy_from_slice(next);
        self.count += 1;
    }

    /// Fills `batch` with rows drawn uniformly with replacement from the filled part
    /// (`np.random.choice(range, batch)`).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R, batch: &mut Batch) {
        let n = self.len();
        assert!(n > 0, "sampling from an empty replay buffer");
        for r in 0..batch.rows() {
            let i = rng.random_range(0..n);
            let row = &self.data[i * ROW..(i + 1) * ROW];
            let rows = batch.rows();
            for c in 0..OBS {
                batch.obs[c * rows + r] = row[c];
                batch.next_obs[c * rows + r] = row[OBS + 2 + c];
            }
            batch.action[r] = row[OBS];
            batch.reward[r] = row[OBS + 1];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn ring_overwrites_oldest_and_samples_only_filled_rows() {
        let mut buf = Replay::new(3);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut batch = Batch::new(64);
        buf.record(&[1.0, 0.0, 0.0], 0.5, -1.0, &[0.0, 1.0, 0.0]);
        buf.sample(&mut rng, &mut batch);
        // one transition: 64 copies of it
        assert!(batch.action.iter().all(|&a| a == 0.5));
        assert!(batch.reward.iter().all(|&r| r == -1.0));
        // feature-major: component c of sample r at c·64 + r
        assert_eq!(
            [
                batch.next_obs[5],
                batch.next_obs[64 + 5],
                batch.next_obs[128 + 5]
            ],
            [0.0, 1.0, 0.0]
        );
        for k in 1..5 {
            buf.record(&[k as f32; 3], f64::from(k), 0.0, &[0.0; 3]);
        }
        assert_eq!(buf.len(), 3);
        buf.sample(&mut rng, &mut batch);
        // rows 0 and 1 were overwritten by k = 3, 4; k = 2 remains
        let mut seen: Vec<f32> = batch.action.clone();
        seen.sort_by(f32::total_cmp);
        seen.dedup();
        assert_eq!(seen, vec![2.0, 3.0, 4.0]);
        for r in 0..64 {
            assert_eq!(batch.obs[r], batch.action[r]);
            assert_eq!(batch.obs[128 + r], batch.action[r]);
        }
    }
}
