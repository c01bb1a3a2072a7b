//! Nelder–Mead refinement of a surrogate-search result (`optimizer.polish`).
//!
//! SPOT stops at the best point its DE or LHD search saw, so the last digits of a proposal are
//! left to chance: on Branin, the search's 2,000·k evaluations still leave proposals about
//! 1e-4 above the optimum. A local simplex search started at that point costs a few hundred
//! cheap surrogate evaluations and needs no random numbers, so turning it on does not shift
//! the tuner's random stream (a run stays reproducible and resumable).
//!
//! The simplex is kept inside the box by projection (each trial point is clamped), the usual
//! bound handling for a polish step whose start is already a good interior or edge point.

use super::BatchObjective;

/// Reflection, expansion, contraction and shrink coefficients (Nelder & Mead's originals).
const ALPHA: f64 = 1.0;
const GAMMA: f64 = 2.0;
const RHO: f64 = 0.5;
const SIGMA: f64 = 0.5;
/// Initial simplex edge as a share of each dimension's range.
const STEP: f64 = 0.05;
/// The simplex has collapsed when every vertex lies within this share of the range of the
/// best one, per dimension, and the values agree to this relative tolerance.
const TOL: f64 = 1e-10;

/// The outcome of a refinement: the best vertex and its value, never worse than the start.
#[derive(Debug, Clone, PartialEq)]
pub struct Polished {
    pub x: Vec<f64>,
    pub y: f64,
    pub evaluations: usize,
}

/// Minimizes `f` near `x0` (whose value `y0` is known) within `[lower, upper]`, spending at
/// most `budget` evaluations. NaN values count as +∞.
pub fn nelder_mead(
    f: &mut BatchObjective<'_>,
    x0: &[f64],
    y0: f64,
    lower: &[f64],
    upper: &[f64],
    budget: usize,
) -> Polished {
    let k = x0.len();
    let clamp = |v: &mut Vec<f64>| {
        for ((x, l), u) in v.iter_mut().zip(lower).zip(upper) {
            *x = x.clamp(*l, *u);
        }
    };
    let mut evaluations = 0;
    let mut eval = |p: &Vec<f64>, evaluations: &mut usize| -> f64 {
        let mut out = [0.0];
        f(std::slice::from_ref(p), &mut out);
        *evaluations += 1;
        if out[0].is_nan() {
            f64::INFINITY
        } else {
            out[0]
        }
    };
    let y0 = if y0.is_nan() { f64::INFINITY } else { y0 };
    if k == 0 || budget < k + 1 {
        return Polished {
            x: x0.to_vec(),
            y: y0,
            evaluations,
        };
    }
    let range: Vec<f64> = lower.iter().zip(upper).map(|(l, u)| u - l).collect();
    // Vertices: x0 and one step along each axis, turned inwards at an upper bound.
    let mut simplex: Vec<(Vec<f64>, f64)> = vec![(x0.to_vec(), y0)];
    for j in 0..k {
        let mut v = x0.to_vec();
        let h = STEP * range[j];
        v[j] = if v[j] + h <= upper[j] {
            v[j] + h
        } else {
            v[j] - h
        };
        clamp(&mut v);
        let y = eval(&v, &mut evaluations);
        simplex.push((v, y));
    }
    let centroid = |s: &[(Vec<f64>, f64)]| -> Vec<f64> {
        let mut c = vec![0.0; k];
        for (v, _) in &s[..k] {
            for (cj, vj) in c.iter_mut().zip(v) {
                *cj += vj / k as f64;
            }
        }
        c
    };
    let along = |c: &[f64], w: &[f64], t: f64| -> Vec<f64> {
        let mut p: Vec<f64> = c.iter().zip(w).map(|(c, w)| c + t * (w - c)).collect();
        clamp(&mut p);
        p
    };
    while evaluations + 2 <= budget {
        // Stable sort: ties keep the earlier vertex, so the start point wins ties.
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (best, worst) = (simplex[0].1, simplex[k].1);
        let flat = (worst - best).abs() <= TOL * best.abs().max(1e-300);
        let small = simplex.iter().all(|(v, _)| {
            v.iter()
                .zip(&simplex[0].0)
                .zip(&range)
                .all(|((a, b), r)| (a - b).abs() <= TOL * r.max(f64::MIN_POSITIVE))
        });
        if flat && small {
            break;
        }
        let c = centroid(&simplex);
        let xr = along(&c, &simplex[k].0, -ALPHA);
        let yr = eval(&xr, &mut evaluations);
        if yr < simplex[0].1 {
            let xe = along(&c, &simplex[k].0, -GAMMA);
            let ye = eval(&xe, &mut evaluations);
            simplex[k] = if ye < yr { (xe, ye) } else { (xr, yr) };
        } else if yr < simplex[k - 1].1 {
            simplex[k] = (xr, yr);
        } else {
            // Contract towards the better of the reflected and the worst point.
            let toward = if yr < simplex[k].1 {
                &xr
            } else {
                &simplex[k].0
            };
            let xc = along(&c, toward, RHO);
            let yc = eval(&xc, &mut evaluations);
            if yc < simplex[k].1.min(yr) {
                simplex[k] = (xc, yc);
            } else {
                if evaluations + k > budget {
                    break;
                }
                let b = simplex[0].0.clone();
                for v in simplex.iter_mut().skip(1) {
                    let p = along(&b, &v.0, SIGMA);
                    let y = eval(&p, &mut evaluations);
                    *v = (p, y);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (x, y) = simplex.swap_remove(0);
    Polished { x, y, evaluations }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(
        f: &dyn Fn(&[f64]) -> f64,
        x0: &[f64],
        lo: &[f64],
        hi: &[f64],
        budget: usize,
    ) -> Polished {
        let y0 = f(x0);
        nelder_mead(
            &mut |pts: &[Vec<f64>], out: &mut [f64]| {
                for (p, o) in pts.iter().zip(out.iter_mut()) {
                    *o = f(p);
                }
            },
            x0,
            y0,
            lo,
            hi,
            budget,
        )
    }

    #[test]
    fn refines_a_smooth_minimum_to_many_digits() {
        let f = |x: &[f64]| (x[0] - 0.3).powi(2) + 10.0 * (x[1] + 0.2).powi(2) + 1.0;
        let r = run(&f, &[0.35, -0.1], &[-1.0, -1.0], &[1.0, 1.0], 400);
        assert!(r.y - 1.0 < 1e-12, "{r:?}");
        assert!(
            (r.x[0] - 0.3).abs() < 1e-5 && (r.x[1] + 0.2).abs() < 1e-5,
            "{r:?}"
        );
        assert!(r.evaluations <= 400);
    }

    #[test]
    fn stays_in_the_box_and_finds_a_minimum_on_its_edge() {
        let f = |x: &[f64]| (x[0] - 2.0).powi(2) + (x[1] - 0.5).powi(2);
        let r = run(&f, &[0.9, 0.4], &[0.0, 0.0], &[1.0, 1.0], 500);
        assert!(r.x.iter().all(|v| (0.0..=1.0).contains(v)), "{r:?}");
        assert!(
            (r.x[0] - 1.0).abs() < 1e-6 && (r.x[1] - 0.5).abs() < 1e-4,
            "{r:?}"
        );
    }

    #[test]
    fn never_returns_worse_than_the_start_and_respects_the_budget() {
        // Start at the minimum of a function with NaN holes: nothing may beat it.
        let f = |x: &[f64]| {
            if x[0] > 0.0 {
                f64::NAN
            } else {
                x[0] * x[0] + x[1] * x[1]
            }
        };
        let r = run(&f, &[0.0, 0.0], &[-1.0, -1.0], &[1.0, 1.0], 50);
        assert_eq!((r.x.clone(), r.y), (vec![0.0, 0.0], 0.0));
        assert!(r.evaluations <= 50);
        // A budget too small for a simplex leaves the start alone.
        let r = run(&f, &[-0.5, 0.5], &[-1.0, -1.0], &[1.0, 1.0], 2);
        assert_eq!((r.x, r.evaluations), (vec![-0.5, 0.5], 0));
    }
}
