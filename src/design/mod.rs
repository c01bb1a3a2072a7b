//! Initial designs: maximin Latin hypercubes, uniform random points.
//!
//! Points are in the tuning scale, integer and factor coordinates already rounded. Replicates
//! are not this module's business: the engine stacks the design block-wise.
//!
//! Faithful to SPOT's `designLHD` / `designUniformRandom` (SPOT's R sources):
//! - one LHD in `[0,1]^d`: per column an independent random permutation of the strata, and a
//!   uniform jitter inside each stratum of width 1/size;
//! - maximin: the first LHD and `retries − 1` more, keeping the one with the largest minimum
//!   pairwise Euclidean distance in `[0,1]^d`, the start points (normalized by the bounds)
//!   included; ties keep the earlier design;
//! - integer/factor columns are widened to `[l − 0.5, u + 0.4999999999999]` before scaling and
//!   then rounded by `floor(v + 0.5)`, so every level gets the same probability mass.
//!
//! Deviation: the start points are returned exactly as given (SPOT round-trips them through
//! the normalization, which can change them by round-off).
//! The random streams are not R's: designs are statistically, not bit-for-bit, comparable.

use crate::plan::VarType;
use rand::seq::SliceRandom;
use rand::{Rng, RngExt};

/// SPOT's upper widening of integer/factor ranges: just under one half, so `floor(v + 0.5)`
/// can never produce `upper + 1`.
const UPPER_WIDENING: f64 = 0.4999999999999;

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
    let mut out = start.to_vec();
    if size == 0 {
        return out;
    }
    let d = lower.len();
    let start_unit: Vec<Vec<f64>> = start
        .iter()
        .map(|p| {
            (0..d)
                .map(|j| {
                    let range = upper[j] - lower[j];
                    let v = p.get(j).copied().unwrap_or(lower[j]);
                    if range > 0.0 {
                        (v - lower[j]) / range
                    } else {
                        0.5
                    }
                })
                .collect()
        })
        .collect();
    let mut best = unit_lhd(rng, d, size);
    if retries > 1 {
        let mut best_dist = min_distance(&best, &start_unit);
        for _ in 1..retries {
            let cand = unit_lhd(rng, d, size);
            let dist = min_distance(&cand, &start_unit);
            if dist > best_dist {
                best = cand;
                best_dist = dist;
            }
        }
    }
    out.extend(
        best.iter()
            .map(|u| to_bounds(u, lower, upper, types, UPPER_WIDENING)),
    );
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
            let u: Vec<f64> = (0..lower.len()).map(|_| rng.random::<f64>()).collect();
            to_bounds(&u, lower, upper, types, UPPER_WIDENING)
        })
        .collect()
}

/// One random jittered Latin hypercube of `size` points in `[0,1]^d` (SPOT `designLHDNorm`).
pub fn unit_lhd<R: Rng + ?Sized>(rng: &mut R, d: usize, size: usize) -> Vec<Vec<f64>> {
    let h = 1.0 / size as f64;
    let mut pts = vec![vec![0.0; d]; size];
    let mut perm: Vec<usize> = (0..size).collect();
    for j in 0..d {
        perm.shuffle(rng);
        for (i, p) in pts.iter_mut().enumerate() {
            let u: f64 = rng.random();
            p[j] = perm[i] as f64 * h + u * h;
        }
    }
    pts
}

/// Minimum pairwise Euclidean distance over `design` and `extra` together (the maximin
/// criterion); infinite for fewer than two points.
pub fn min_distance(design: &[Vec<f64>], extra: &[Vec<f64>]) -> f64 {
    let all: Vec<&Vec<f64>> = extra.iter().chain(design.iter()).collect();
    let mut best = f64::INFINITY;
    for i in 0..all.len() {
        for j in (i + 1)..all.len() {
            let s: f64 = all[i]
                .iter()
                .zip(all[j].iter())
                .map(|(a, b)| (a - b) * (a - b))
                .sum();
            best = best.min(s);
        }
    }
    best.sqrt()
}

/// Maps a unit-cube point to the bounds; integer/factor columns widened and rounded half up.
fn to_bounds(u: &[f64], lower: &[f64], upper: &[f64], types: &[VarType], widen: f64) -> Vec<f64> {
    u.iter()
        .enumerate()
        .map(|(j, &uj)| {
            let numeric = types.get(j).is_none_or(|t| *t == VarType::Numeric);
            if numeric {
                lower[j] + uj * (upper[j] - lower[j])
            } else {
                let l = lower[j] - 0.5;
                let h = upper[j] + widen;
                (l + uj * (h - l) + 0.5).floor()
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn every_column_has_one_point_per_stratum() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for &size in &[1usize, 2, 5, 17] {
            let lower = [-5.0, 0.0, 10.0];
            let upper = [10.0, 15.0, 11.0];
            let types = [VarType::Numeric; 3];
            let x = lhd(&mut rng, &lower, &upper, &types, size, 5, &[]);
            assert_eq!(x.len(), size);
            for j in 0..3 {
                let mut seen = vec![false; size];
                for p in &x {
                    let u = (p[j] - lower[j]) / (upper[j] - lower[j]);
                    assert!((0.0..1.0).contains(&u), "outside the box: {u}");
                    let s = (u * size as f64).floor() as usize;
                    assert!(!seen[s], "stratum {s} of column {j} hit twice");
                    seen[s] = true;
                }
                assert!(seen.iter().all(|&b| b));
            }
        }
    }

    #[test]
    fn start_points_come_first_unchanged() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let start = vec![vec![0.123456789, 3.0]];
        let x = lhd(
            &mut rng,
            &[0.0, 1.0],
            &[1.0, 4.0],
            &[VarType::Numeric, VarType::Integer],
            4,
            3,
            &start,
        );
        assert_eq!(x.len(), 5);
        assert_eq!(x[0], start[0]);
    }

    #[test]
    fn integer_levels_are_equally_likely_edges_included() {
        // 4 levels, 4000 points of one LHD: each level gets exactly 1000 points, because the
        // widened range splits into 4 strata of equal width (up to the 1e-13 shortfall).
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let x = lhd(&mut rng, &[1.0], &[4.0], &[VarType::Factor], 4000, 1, &[]);
        let mut counts = [0usize; 4];
        for p in &x {
            assert_eq!(p[0], p[0].round(), "not rounded: {}", p[0]);
            counts[(p[0] as usize) - 1] += 1;
        }
        for c in counts {
            assert!((999..=1001).contains(&c), "counts {counts:?}");
        }
        let u = uniform(&mut rng, &[1.0], &[4.0], &[VarType::Integer], 4000);
        let mut counts = [0usize; 4];
        for p in &u {
            counts[(p[0] as usize) - 1] += 1;
        }
        for c in counts {
            assert!((850..=1150).contains(&c), "counts {counts:?}");
        }
    }

    #[test]
    fn maximin_is_no_worse_than_one_random_lhd() {
        // Same stream: the first candidate of the maximin search is exactly the single LHD.
        for seed in 0..20 {
            let lower = [0.0; 3];
            let upper = [1.0; 3];
            let types = [VarType::Numeric; 3];
            let one = lhd(
                &mut ChaCha8Rng::seed_from_u64(seed),
                &lower,
                &upper,
                &types,
                10,
                1,
                &[],
            );
            let best = lhd(
                &mut ChaCha8Rng::seed_from_u64(seed),
                &lower,
                &upper,
                &types,
                10,
                10,
                &[],
            );
            assert!(min_distance(&best, &[]) >= min_distance(&one, &[]));
        }
        // And on average clearly better than independent single LHDs.
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        let (mut single, mut maximin) = (0.0, 0.0);
        for _ in 0..30 {
            single += min_distance(&unit_lhd(&mut rng, 3, 10), &[]);
            maximin += min_distance(
                &lhd(
                    &mut rng,
                    &[0.0; 3],
                    &[1.0; 3],
                    &[VarType::Numeric; 3],
                    10,
                    10,
                    &[],
                ),
                &[],
            );
        }
        assert!(maximin > single, "maximin {maximin} vs single {single}");
    }
}
