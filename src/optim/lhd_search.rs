//! SPOT's `optimLHD`, the reference's default surrogate optimizer: evaluate one maximin Latin
//! hypercube of `fun_evals` points (the best of `retries` random LHDs, SPOT uses 100) and
//! return its best point. Cheap and global, but with no refinement: the proposal is only as
//! fine as the design's strata.

use super::{BatchObjective, DeResult};
use crate::design;
use crate::plan::VarType;
use rand::Rng;

/// Maximin LHDs tried by SPOT's `optimLHD`.
pub const SPOT_RETRIES: usize = 100;

/// The best of one maximin LHD of `fun_evals` points (at least one), evaluated by `f`.
/// Ties keep the earlier point; NaN values rank last.
pub fn lhd_search<R: Rng + ?Sized>(
    f: &mut dyn FnMut(&[f64]) -> f64,
    lower: &[f64],
    upper: &[f64],
    fun_evals: usize,
    retries: usize,
    rng: &mut R,
) -> DeResult {
    lhd_search_batch(
        &mut |pts: &[Vec<f64>], out: &mut [f64]| {
            for (p, o) in pts.iter().zip(out.iter_mut()) {
                *o = f(p);
            }
        },
        lower,
        upper,
        fun_evals,
        retries,
        rng,
    )
}

/// [`lhd_search`] with a batch objective: `f(points, values)` fills `values[i]`.
pub fn lhd_search_batch<R: Rng + ?Sized>(
    f: &mut BatchObjective<'_>,
    lower: &[f64],
    upper: &[f64],
    fun_evals: usize,
    retries: usize,
    rng: &mut R,
) -> DeResult {
    let n = fun_evals.max(1);
    // The search box is continuous: types are the caller's business (predict rounds).
    let types = vec![VarType::Numeric; lower.len()];
    let pts = design::lhd(rng, lower, upper, &types, n, retries.max(1), &[]);
    let mut val = vec![f64::NAN; n];
    f(&pts, &mut val);
    let mut ib = 0;
    for i in 1..n {
        if val[i] < val[ib] || (val[ib].is_nan() && !val[i].is_nan()) {
            ib = i;
        }
    }
    DeResult {
        x: pts[ib].clone(),
        y: val[ib],
        evaluations: n,
        generations: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn finds_the_best_of_its_points() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut seen = Vec::new();
        let r = lhd_search(
            &mut |x: &[f64]| {
                let v = (x[0] - 0.3).powi(2) + (x[1] + 0.2).powi(2);
                seen.push(v);
                v
            },
            &[-1.0, -1.0],
            &[1.0, 1.0],
            100,
            10,
            &mut rng,
        );
        assert_eq!(r.evaluations, 100);
        assert_eq!(seen.len(), 100);
        assert_eq!(r.y, seen.iter().copied().fold(f64::INFINITY, f64::min));
        // 100 space-filling points in [-1,1]^2 sit about 0.2 apart: the best is that close.
        assert!(r.y < 0.05, "{r:?}");
    }
}
