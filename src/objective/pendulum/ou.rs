//! Ornstein–Uhlenbeck exploration noise, as the tutorial's `OUActionNoise`, in f64.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

pub const THETA: f64 = 0.15;
pub const DT: f64 = 0.01;
pub const SIGMA: f64 = 0.2;

/// `x ← x + θ(μ − x)dt + σ√dt·N(0, 1)`, μ = 0, x₀ = 0; the tutorial never resets it between
/// episodes, and neither do we.
#[derive(Debug, Clone, Default)]
pub struct OuNoise {
    x: f64,
}

impl OuNoise {
    pub fn new() -> OuNoise {
        OuNoise { x: 0.0 }
    }

    pub fn sample<R: Rng + ?Sized>(&mut self, rng: &mut R) -> f64 {
        let n: f64 = StandardNormal.sample(rng);
        self.x = self.x + THETA * (0.0 - self.x) * DT + SIGMA * DT.sqrt() * n;
        self.x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn follows_the_recursion_and_reaches_the_stationary_spread() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut replay = rng.clone();
        let mut ou = OuNoise::new();
        let first = ou.sample(&mut rng);
        let n: f64 = StandardNormal.sample(&mut replay);
        assert!((first - 0.02 * n).abs() < 1e-15);
        let second = ou.sample(&mut rng);
        let n2: f64 = StandardNormal.sample(&mut replay);
        assert!((second - (0.9985 * first + 0.02 * n2)).abs() < 1e-15);
        // stationary sd 0.2 / √(0.3 − 0.000225) ≈ 0.365; long run, loose band
        let xs: Vec<f64> = (0..200_000).map(|_| ou.sample(&mut rng)).collect();
        let var = xs.iter().map(|x| x * x).sum::<f64>() / xs.len() as f64;
        assert!((var.sqrt() - 0.365).abs() < 0.05, "sd {}", var.sqrt());
    }
}
