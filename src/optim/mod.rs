//! Optimizers on the surrogate and in the likelihood fit: Differential Evolution as
//! SPOT's `optimDE` ([`de`], [`de_batch`]) and SPOT's default surrogate optimizer `optimLHD`
//! ([`lhd_search`]: the best point of one maximin Latin hypercube), and a Nelder–Mead
//! refinement of either's result ([`nelder_mead`], `optimizer.polish`; SPOT has none).

mod de;
mod lhd_search;
pub mod multistart;
mod nelder_mead;

pub use de::{de_batch, generations};
pub use lhd_search::{SPOT_RETRIES, lhd_search, lhd_search_batch};
pub use nelder_mead::{Polished, nelder_mead};

use crate::plan::{OptimizerControl, VarType};
use rand::Rng;

/// The box the surrogate search runs over (decision D4): integer and factor dimensions widened
/// by ±0.5, so that after rounding (half to even) and clamping every level, the two edge
/// levels included, owns a unit-wide share of the search space. SPOT searches `[lower, upper]`
/// itself, which gives the edge levels half the share of the others, as in SPOT's R sources.
pub fn search_bounds(lower: &[f64], upper: &[f64], types: &[VarType]) -> (Vec<f64>, Vec<f64>) {
    lower
        .iter()
        .zip(upper)
        .enumerate()
        .map(|(j, (&l, &u))| match types.get(j) {
            Some(VarType::Integer | VarType::Factor) => (l - 0.5, u + 0.5),
            _ => (l, u),
        })
        .unzip()
}

/// A batch objective: `f(points, values)` fills `values[i]` with the value at `points[i]`,
/// in any order (or in parallel); the searches draw all their random numbers before calling it.
pub type BatchObjective<'a> = dyn FnMut(&[Vec<f64>], &mut [f64]) + 'a;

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

    /// The plan's surrogate-search settings; a population of 0 means SPOT's 10 × `dim`.
    pub fn from_optimizer(opt: &OptimizerControl, dim: usize) -> DeConfig {
        let mut cfg = DeConfig::spot(dim, opt.fun_evals);
        if opt.population > 0 {
            cfg.population = opt.population.max(4);
        }
        cfg.f = opt.f;
        cfg.cr = opt.cr;
        cfg
    }
}

/// The outcome of a search; `generations` is 0 for [`lhd_search`].
#[derive(Debug, Clone, PartialEq)]
pub struct DeResult {
    pub x: Vec<f64>,
    pub y: f64,
    pub evaluations: usize,
    pub generations: usize,
}

/// Minimizes `f` over the box `[lower, upper]` by DEoptim's local-to-best DE (see
/// [`de_batch`]). Never returns a NaN objective value as the best unless every evaluation was
/// NaN.
pub fn de<R: Rng + ?Sized>(
    f: &mut dyn FnMut(&[f64]) -> f64,
    lower: &[f64],
    upper: &[f64],
    cfg: &DeConfig,
    rng: &mut R,
) -> DeResult {
    de_batch(
        &mut |pts: &[Vec<f64>], out: &mut [f64]| {
            for (p, o) in pts.iter().zip(out.iter_mut()) {
                *o = f(p);
            }
        },
        lower,
        upper,
        cfg,
        rng,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn search_bounds_widen_only_integer_and_factor_dimensions() {
        let (l, u) = search_bounds(
            &[0.0, 1.0, 1.0],
            &[1.0, 5.0, 3.0],
            &[VarType::Numeric, VarType::Integer, VarType::Factor],
        );
        assert_eq!(l, vec![0.0, 0.5, 0.5]);
        assert_eq!(u, vec![1.0, 5.5, 3.5]);
    }

    #[test]
    fn optimizer_control_maps_to_de_settings() {
        let opt = OptimizerControl {
            kind: crate::plan::OptimizerKind::De,
            fun_evals: 2400,
            population: 0,
            f: 0.7,
            cr: 0.9,
            restarts: 1,
            polish: 0,
            multistart: 0,
        };
        let c = DeConfig::from_optimizer(&opt, 6);
        assert_eq!((c.population, c.fun_evals, c.f, c.cr), (60, 2400, 0.7, 0.9));
        let c = DeConfig::from_optimizer(
            &OptimizerControl {
                population: 2,
                ..opt
            },
            6,
        );
        assert_eq!(c.population, 4);
    }
}
