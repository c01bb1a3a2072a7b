//! Optimizers on the surrogate and in the likelihood fit: Differential Evolution (issue 3).
//!
//! PLACEHOLDER body (random search) until DEoptim's local-to-best strategy lands; the
//! signatures are the contract the engine and the Kriging fit code against.

use rand::{Rng, RngExt};

/// Settings of one DE run (SPOT `optimDE`).
#[derive(Debug, Clone, PartialEq)]
pub struct DeConfig {
    /// Population size NP (SPOT: 10 × dimension, at least 4).
    pub population: usize,
    /// Evaluation budget; generations = max(1, ⌊(budget − NP) / NP⌋).
    pub fun_evals: usize,
    /// Weighting factor F.
    pub f: f64,
    /// Crossover probability CR.
    pub cr: f64,
}

impl DeConfig {
    /// SPOT's defaults for a `dim`-dimensional search with `fun_evals` evaluations.
    pub fn spot(dim: usize, fun_evals: usize) -> DeConfig {
        DeConfig {
            population: (10 * dim).max(4),
            fun_evals,
            f: 0.8,
            cr: 0.5,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct DeResult {
    pub x: Vec<f64>,
    pub y: f64,
    pub evaluations: usize,
    pub generations: usize,
}

/// Minimizes `f` over the box `[lower, upper]`. Never returns a NaN objective value as the
/// best unless every evaluation was NaN.
pub fn de<R: Rng + ?Sized>(
    f: &mut dyn FnMut(&[f64]) -> f64,
    lower: &[f64],
    upper: &[f64],
    cfg: &DeConfig,
    rng: &mut R,
) -> DeResult {
    let mut best = (lower.to_vec(), f64::INFINITY);
    for _ in 0..cfg.fun_evals.max(1) {
        let x: Vec<f64> = lower
            .iter()
            .zip(upper)
            .map(|(&l, &u)| l + rng.random::<f64>() * (u - l))
            .collect();
        let y = f(&x);
        if y <= best.1 || best.1.is_nan() {
            best = (x, y);
        }
    }
    DeResult {
        x: best.0,
        y: best.1,
        evaluations: cfg.fun_evals.max(1),
        generations: 0,
    }
}
