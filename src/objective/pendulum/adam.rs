//! Keras' Adam, in f32 as Keras runs it.
//!
//! Keras adds ε to √v (not to the bias-corrected √v̂) and folds both bias corrections into the
//! step size: `α_t = lr · √(1 − β₂ᵗ) / (1 − β₁ᵗ)`, `w ← w − α_t · m / (√v + ε)`.

pub const BETA_1: f32 = 0.9;
pub const BETA_2: f32 = 0.999;
pub const EPSILON: f32 = 1e-7;

/// Adam state for one flat parameter vector.
#[derive(Debug, Clone)]
pub struct Adam {
    lr: f32,
    m: Vec<f32>,
    v: Vec<f32>,
    /// Steps taken so far (Keras' `iterations`).
    t: u64,
}

impl Adam {
    pub fn new(lr: f32, len: usize) -> Adam {
        Adam {
            lr,
            m: vec![0.0; len],
            v: vec![0.0; len],
            t: 0,
        }
    }

    /// One update of `params` with `grads`, in Keras' order of operations.
    pub fn step(&mut self, params: &mut [f32], grads: &[f32]) {
        assert!(params.len() == self.m.len() && grads.len() == self.m.len());
        self.t += 1;
        // Keras casts the step count to the variable's dtype and takes the powers there.
        let t = self.t as f32;
        let alpha = self.lr * (1.0 - BETA_2.powf(t)).sqrt() / (1.0 - BETA_1.powf(t));
        let (c1, c2) = (1.0 - BETA_1, 1.0 - BETA_2);
        for (((w, g), m), v) in params
            .iter_mut()
            .zip(grads)
            .zip(&mut self.m)
            .zip(&mut self.v)
        {
            *m += (g - *m) * c1;
            *v += (g * g - *v) * c2;
            *w -= (*m * alpha) / (v.sqrt() + EPSILON);
        }
    }
}

/// Soft target update `w′ ← τ·w + (1 − τ)·w′`.
pub fn soft_update(target: &mut [f32], source: &[f32], tau: f32) {
    let keep = 1.0 - tau;
    for (t, s) in target.iter_mut().zip(source) {
        *t = tau * s + keep * *t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Keras' `Adam.update_step`, transcribed line by line in f64 over several steps.
    fn keras_reference(lr: f64, w0: &[f64], grads: &[Vec<f64>]) -> Vec<f64> {
        let (b1, b2, eps) = (0.9f64, 0.999f64, 1e-7f64);
        let mut w = w0.to_vec();
        let mut m = vec![0.0; w.len()];
        let mut v = vec![0.0; w.len()];
        for (step, g) in grads.iter().enumerate() {
            let local_step = (step + 1) as f64;
            let beta_1_power = b1.powf(local_step);
            let beta_2_power = b2.powf(local_step);
            let alpha = lr * (1.0 - beta_2_power).sqrt() / (1.0 - beta_1_power);
            for i in 0..w.len() {
                m[i] += (g[i] - m[i]) * (1.0 - b1);
                v[i] += (g[i] * g[i] - v[i]) * (1.0 - b2);
                w[i] -= (m[i] * alpha) / (v[i].sqrt() + eps);
            }
        }
        w
    }

    #[test]
    fn matches_keras_update_formula() {
        let w0 = [0.5f64, -0.25, 1.0, 0.0, 3.0];
        let grads: Vec<Vec<f64>> = (0..25)
            .map(|s| {
                (0..5)
                    .map(|i| ((s * 5 + i) as f64 * 0.7).sin() * 10f64.powi(i - 3))
                    .collect()
            })
            .collect();
        let want = keras_reference(0.002, &w0, &grads);
        let mut w: Vec<f32> = w0.iter().map(|&x| x as f32).collect();
        let mut adam = Adam::new(0.002, 5);
        for g in &grads {
            let g32: Vec<f32> = g.iter().map(|&x| x as f32).collect();
            adam.step(&mut w, &g32);
        }
        for (a, b) in w.iter().zip(&want) {
            assert!((f64::from(*a) - b).abs() < 2e-6, "{a} vs {b}");
        }
        // the first step moves every weight with a nonzero gradient by ≈ lr (sign of g)
        let mut w1 = [0.0f32; 2];
        Adam::new(0.01, 2).step(&mut w1, &[4.0, -1e-2]);
        assert!(
            (w1[0] + 0.01).abs() < 1e-6 && (w1[1] - 0.01).abs() < 1e-5,
            "{w1:?}"
        );
    }

    #[test]
    fn epsilon_is_added_to_sqrt_v() {
        // A tiny gradient shows the ε-hat form: the step is lr·g/(|g| + ε·…) rather than lr.
        let g = 1e-7f32;
        let mut w = [0.0f32];
        Adam::new(1.0, 1).step(&mut w, &[g]);
        // m = 0.1 g, v = 0.001 g², α = √0.001 / 0.1 ⇒ Δ = α·0.1g / (√0.001·g + ε)
        let want = (0.001f64.sqrt() * 1e-7) / (0.001f64.sqrt() * 1e-7 + 1e-7);
        assert!(
            (f64::from(-w[0]) - want).abs() < 1e-5,
            "{} vs {want}",
            -w[0]
        );
    }

    #[test]
    fn soft_update_blends() {
        let mut t = [1.0f32, 0.0];
        soft_update(&mut t, &[0.0, 1.0], 0.25);
        assert_eq!(t, [0.75, 0.25]);
    }
}
