//! Candidates plus bounded local search: the second search of the infill criterion after
//! DE or LHD (`optimizer.multistart`; on under the default profile and for the GP,
//! docs/engine.md, "The default profile" and "The GP model").
//!
//! Half the budget goes to candidates: uniform points of the box and perturbations of given
//! incumbents (each coordinate moved, with probability 1/2, by a normal step of 0.1 of the
//! range, clamped). The best few then start a projected gradient descent with
//! finite-difference gradients: a step is clamped to the box, so a search heading out of the
//! box slides along its faces into a corner, which DE's random mutations rarely hit exactly.

use super::BatchObjective;
use rand::{Rng, RngExt};

/// Local searches started from the best candidates.
const STARTS: usize = 5;
/// Relative finite-difference step of a numeric coordinate.
const FD: f64 = 1e-5;

/// The result: the best point and its value.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    pub x: Vec<f64>,
    pub y: f64,
}

fn clamp(v: &mut [f64], lower: &[f64], upper: &[f64]) {
    for ((x, l), u) in v.iter_mut().zip(lower).zip(upper) {
        *x = x.clamp(*l, *u);
    }
}

/// Minimizes `f` over `[lower, upper]` with about `budget` evaluations. `step_one` marks the
/// coordinates whose finite difference is a whole unit (integers; their values are rounded
/// by `f`'s caller), `skip` those with no gradient at all (factors). All random numbers are
/// drawn before the local phase, which draws none.
#[allow(clippy::too_many_arguments)]
pub fn multistart<R: Rng + ?Sized>(
    f: &mut BatchObjective<'_>,
    lower: &[f64],
    upper: &[f64],
    incumbents: &[Vec<f64>],
    step_one: &[bool],
    skip: &[bool],
    budget: usize,
    rng: &mut R,
) -> Found {
    let d = lower.len();
    let width: Vec<f64> = lower.iter().zip(upper).map(|(l, u)| u - l).collect();
    let n_cand = (budget / 2).max(STARTS);
    let n_pert = if incumbents.is_empty() { 0 } else { n_cand / 2 };
    let mut cand: Vec<Vec<f64>> = Vec::with_capacity(n_cand);
    for i in 0..n_pert {
        let base = &incumbents[i % incumbents.len()];
        let mut p = base.clone();
        for j in 0..d {
            if rng.random::<f64>() < 0.5 {
                // Box–Muller normal step.
                let (u1, u2) = (rng.random::<f64>().max(1e-300), rng.random::<f64>());
                let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                p[j] += 0.1 * width[j] * z;
            }
        }
        clamp(&mut p, lower, upper);
        cand.push(p);
    }
    while cand.len() < n_cand {
        cand.push(
            (0..d)
                .map(|j| lower[j] + rng.random::<f64>() * width[j])
                .collect(),
        );
    }
    let mut vals = vec![0.0; cand.len()];
    f(&cand, &mut vals);
    for v in &mut vals {
        if v.is_nan() {
            *v = f64::INFINITY;
        }
    }
    let mut order: Vec<usize> = (0..cand.len()).collect();
    order.sort_by(|a, b| vals[*a].total_cmp(&vals[*b]).then(a.cmp(b)));
    let mut best = Found {
        x: cand[order[0]].clone(),
        y: vals[order[0]],
    };
    let per_start = (budget - budget / 2) / STARTS;
    for &s in order.iter().take(STARTS) {
        let r = descend(
            f, &cand[s], vals[s], lower, upper, step_one, skip, per_start,
        );
        if r.y < best.y {
            best = r;
        }
    }
    best
}

/// Projected gradient descent with central differences and a halving line search.
#[allow(clippy::too_many_arguments)]
fn descend(
    f: &mut BatchObjective<'_>,
    x0: &[f64],
    y0: f64,
    lower: &[f64],
    upper: &[f64],
    step_one: &[bool],
    skip: &[bool],
    budget: usize,
) -> Found {
    let d = x0.len();
    let width: Vec<f64> = lower.iter().zip(upper).map(|(l, u)| u - l).collect();
    let mut x = x0.to_vec();
    let mut y = y0;
    let mut used = 0;
    let mut step = 0.1;
    let eval = |f: &mut BatchObjective<'_>, pts: &[Vec<f64>]| -> Vec<f64> {
        let mut out = vec![0.0; pts.len()];
        f(pts, &mut out);
        out.into_iter()
            .map(|v| if v.is_nan() { f64::INFINITY } else { v })
            .collect()
    };
    while used + 2 * d < budget && step > 1e-9 {
        // Central differences (one-sided at a bound), in units of the range.
        let mut pts = Vec::with_capacity(2 * d);
        for j in 0..d {
            let h = if step_one[j] { 1.0 } else { FD * width[j] };
            let (mut a, mut b) = (x.clone(), x.clone());
            a[j] = (x[j] + h).min(upper[j]);
            b[j] = (x[j] - h).max(lower[j]);
            pts.push(a);
            pts.push(b);
        }
        let v = eval(f, &pts);
        used += 2 * d;
        let mut g = vec![0.0; d];
        for j in 0..d {
            let span = pts[2 * j][j] - pts[2 * j + 1][j];
            if skip[j] || span <= 0.0 || !v[2 * j].is_finite() || !v[2 * j + 1].is_finite() {
                continue;
            }
            // Gradient per unit of range.
            g[j] = (v[2 * j] - v[2 * j + 1]) / span * width[j];
        }
        let gn = g.iter().map(|v| v * v).sum::<f64>().sqrt();
        if gn == 0.0 || !gn.is_finite() {
            break;
        }
        let mut improved = false;
        while used < budget && step > 1e-9 {
            let mut p: Vec<f64> = (0..d).map(|j| x[j] - step * g[j] / gn * width[j]).collect();
            clamp(&mut p, lower, upper);
            let v = eval(f, std::slice::from_ref(&p))[0];
            used += 1;
            if v < y {
                (x, y) = (p, v);
                step *= 2.0;
                improved = true;
                break;
            }
            step *= 0.5;
        }
        if !improved {
            break;
        }
    }
    Found { x, y }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// A linear function's minimum is a corner; the search lands on it exactly.
    #[test]
    fn reaches_a_corner_exactly() {
        let mut f = |pts: &[Vec<f64>], out: &mut [f64]| {
            for (o, p) in out.iter_mut().zip(pts) {
                *o = p[0] - 2.0 * p[1] + 0.5 * p[2];
            }
        };
        let (lo, hi) = (vec![0.0, -1.0, 2.0], vec![1.0, 3.0, 5.0]);
        let r = multistart(
            &mut f,
            &lo,
            &hi,
            &[vec![0.5, 0.0, 3.0]],
            &[false; 3],
            &[false; 3],
            600,
            &mut ChaCha8Rng::seed_from_u64(1),
        );
        assert_eq!(r.x, vec![0.0, 3.0, 2.0]);
        assert_eq!(r.y, -6.0 + 1.0);
    }

    /// An interior quadratic minimum is found to a small tolerance, deterministically.
    #[test]
    fn finds_an_interior_minimum() {
        let mut f = |pts: &[Vec<f64>], out: &mut [f64]| {
            for (o, p) in out.iter_mut().zip(pts) {
                *o = (p[0] - 0.3).powi(2) + 10.0 * (p[1] - 0.7).powi(2);
            }
        };
        let run = |f: &mut BatchObjective<'_>| {
            multistart(
                f,
                &[0.0, 0.0],
                &[1.0, 1.0],
                &[],
                &[false; 2],
                &[false; 2],
                800,
                &mut ChaCha8Rng::seed_from_u64(4),
            )
        };
        let r = run(&mut f);
        assert!(r.y < 1e-6, "{r:?}");
        assert_eq!(r, run(&mut f));
    }
}
