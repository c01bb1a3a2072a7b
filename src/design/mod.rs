//! Initial designs: maximin Latin hypercubes, uniform random points (issue 3).
//!
//! Points are in the tuning scale, integer and factor coordinates already rounded. Replicates
//! are not this module's business: the engine stacks the design block-wise.
//!
//! PLACEHOLDER bodies (uniform sampling) until the SPOT `designLHD` lands; the signatures are
//! the contract the engine codes against.

use crate::plan::VarType;
use rand::{Rng, RngExt};

/// SPOT's `designLHD`: the start points first (unchanged), then `size` points of the best of
/// `retries` random jittered Latin hypercubes (maximin, start points included in the distance).
pub fn lhd<R: Rng + ?Sized>(
    rng: &mut R,
    lower: &[f64],
    upper: &[f64],
    types: &[VarType],
    size: usize,
    retries: usize,
    start: &[Vec<f64>],
) -> Vec<Vec<f64>> {
    let _ = retries;
    let mut out = start.to_vec();
    out.extend(uniform(rng, lower, upper, types, size));
    out
}

/// SPOT's `designUniformRandom`: `size` iid uniform points, integer/factor widened and rounded.
pub fn uniform<R: Rng + ?Sized>(
    rng: &mut R,
    lower: &[f64],
    upper: &[f64],
    types: &[VarType],
    size: usize,
) -> Vec<Vec<f64>> {
    (0..size)
        .map(|_| {
            lower
                .iter()
                .zip(upper)
                .zip(types)
                .map(|((&l, &u), t)| {
                    let v: f64 = l + rng.random::<f64>() * (u - l);
                    if *t == VarType::Numeric { v } else { v.round() }
                })
                .collect()
        })
        .collect()
}
