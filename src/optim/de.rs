//! Differential Evolution as SPOT's `optimDE` runs it: DEoptim 2.2-8, strategy 2
//! ("DE/local-to-best/1/bin").
//!
//! Faithful parts:
//! - uniform random initial population of NP members (no LHS), evaluated in order; the best is
//!   found with `≤`, so among equal values the last member (as in `de4_0.c`; the reference
//!   note says "first", the code says otherwise);
//! - per generation and member i: three distinct random indices r1, r2, r3 ≠ i (r1 is drawn
//!   but unused by strategy 2, as in DEoptim); a random start component j; then the cyclic
//!   run `trial_j = x_ij + F·(best_j − x_ij) + F·(x_r2,j − x_r3,j)`, continued while
//!   `U(0,1) < CR` and fewer than D components were changed. This is the *exponential*
//!   crossover DEoptim really performs, despite the "bin" in the name;
//! - `best` is the best member as of the start of the generation;
//! - a component below `lower` becomes `lower + U·(upper − lower)`, one above `upper` becomes
//!   `upper − U·(upper − lower)`;
//! - synchronous generations: the whole trial population is built, then evaluated, then
//!   selected with `f(trial) ≤ f(x_i)`; the global best is updated with `≤`;
//! - `itermax = max(1, ⌊(budget − NP)/NP⌋)`, so NP·(itermax + 1) evaluations.
//!
//! Deviations: NP is raised to 4 where smaller (DEoptim refuses NP < 4). A NaN objective value
//! ranks below every number: a trial with a number replaces a member whose value is NaN (in
//! DEoptim such a member stays forever, since `x ≤ NaN` is false), and a NaN trial never
//! replaces anything. The random streams are not R's.
//!
//! The population is evaluated through a batch callback ([`de_batch`]), so a caller may
//! evaluate it in parallel: every random draw happens before the batch is handed over, hence
//! the result depends only on the values returned, never on the order of evaluation.

use super::{BatchObjective, DeConfig, DeResult};
use rand::{Rng, RngExt};

/// `a` is at least as good as `b`: `a ≤ b`, NaN worst.
#[inline]
fn no_worse(a: f64, b: f64) -> bool {
    a <= b || (b.is_nan() && !a.is_nan())
}

/// DEoptim generations for a budget: `max(1, ⌊(budget − NP)/NP⌋)`.
pub fn generations(fun_evals: usize, population: usize) -> usize {
    let np = population.max(1);
    (fun_evals.saturating_sub(np) / np).max(1)
}

/// DE with a batch objective: `f(points, values)` must fill `values[i]` with the objective
/// value of `points[i]`. See the module docs for the algorithm.
pub fn de_batch<R: Rng + ?Sized>(
    f: &mut BatchObjective<'_>,
    lower: &[f64],
    upper: &[f64],
    cfg: &DeConfig,
    rng: &mut R,
) -> DeResult {
    let d = lower.len();
    let np = cfg.population.max(4);
    let itermax = generations(cfg.fun_evals, np);
    let width: Vec<f64> = lower.iter().zip(upper).map(|(l, u)| u - l).collect();

    let mut pop: Vec<Vec<f64>> = (0..np)
        .map(|_| {
            (0..d)
                .map(|j| lower[j] + rng.random::<f64>() * width[j])
                .collect()
        })
        .collect();
    let mut val = vec![f64::NAN; np];
    f(&pop, &mut val);
    let mut evaluations = np;
    // DEoptim scans with `≤`: among equal values the last member is the best.
    let mut ibest = 0;
    for i in 1..np {
        if no_worse(val[i], val[ibest]) {
            ibest = i;
        }
    }
    if d == 0 {
        return DeResult {
            x: Vec::new(),
            y: val[ibest],
            evaluations,
            generations: 0,
        };
    }

    let mut trial = pop.clone();
    let mut tval = vec![f64::NAN; np];
    for _ in 0..itermax {
        let best_prev = pop[ibest].clone();
        for i in 0..np {
            let (_r1, r2, r3) = three_others(rng, np, i);
            let t = &mut trial[i];
            t.copy_from_slice(&pop[i]);
            let mut j = rng.random_range(0..d);
            let mut k = 0;
            loop {
                t[j] = pop[i][j]
                    + cfg.f * (best_prev[j] - pop[i][j])
                    + cfg.f * (pop[r2][j] - pop[r3][j]);
                j = (j + 1) % d;
                k += 1;
                if !(rng.random::<f64>() < cfg.cr && k < d) {
                    break;
                }
            }
            for j in 0..d {
                if t[j] < lower[j] {
                    t[j] = lower[j] + rng.random::<f64>() * width[j];
                }
                if t[j] > upper[j] {
                    t[j] = upper[j] - rng.random::<f64>() * width[j];
                }
            }
        }
        f(&trial, &mut tval);
        evaluations += np;
        for i in 0..np {
            if no_worse(tval[i], val[i]) {
                std::mem::swap(&mut pop[i], &mut trial[i]);
                val[i] = tval[i];
                if no_worse(val[i], val[ibest]) {
                    ibest = i;
                }
            }
        }
    }
    DeResult {
        x: pop[ibest].clone(),
        y: val[ibest],
        evaluations,
        generations: itermax,
    }
}

/// Three distinct indices in `0..np`, all different from `i` (urn sampling; `np ≥ 4`).
fn three_others<R: Rng + ?Sized>(rng: &mut R, np: usize, i: usize) -> (usize, usize, usize) {
    let mut draw = |taken: &[usize]| loop {
        let r = rng.random_range(0..np);
        if r != i && !taken.contains(&r) {
            return r;
        }
    };
    let r1 = draw(&[]);
    let r2 = draw(&[r1]);
    let r3 = draw(&[r1, r2]);
    (r1, r2, r3)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objective::functions::rosenbrock;
    use crate::optim::de;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn rastrigin(x: &[f64]) -> f64 {
        10.0 * x.len() as f64
            + x.iter()
                .map(|v| v * v - 10.0 * (2.0 * std::f64::consts::PI * v).cos())
                .sum::<f64>()
    }

    #[test]
    fn budget_maps_to_generations_as_optim_de() {
        assert_eq!(generations(400 * 6, 60), 39);
        assert_eq!(generations(200 * 7, 70), 19);
        assert_eq!(generations(10, 60), 1);
        let cfg = DeConfig::spot(3, 400 * 3);
        let mut calls = 0;
        let r = de(
            &mut |x: &[f64]| {
                calls += 1;
                x.iter().map(|v| v * v).sum()
            },
            &[-1.0; 3],
            &[1.0; 3],
            &cfg,
            &mut ChaCha8Rng::seed_from_u64(1),
        );
        assert_eq!(r.generations, 39);
        assert_eq!(r.evaluations, 30 * 40);
        assert_eq!(calls, 30 * 40);
    }

    #[test]
    fn stays_in_bounds_and_never_returns_nan_when_numbers_exist() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let cfg = DeConfig::spot(2, 400);
        let r = de(
            &mut |x: &[f64]| {
                assert!(x.iter().all(|v| (-2.0..=3.0).contains(v)), "{x:?}");
                if x[0] > 0.0 {
                    f64::NAN
                } else {
                    x[0] * x[0] + x[1]
                }
            },
            &[-2.0; 2],
            &[3.0; 2],
            &cfg,
            &mut rng,
        );
        assert!(!r.y.is_nan());
        assert!(r.x[0] <= 0.0);
    }

    #[test]
    fn rosenbrock_2d_reaches_the_optimum() {
        // 2-D: NP 20, budget 4000 → 199 generations.
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let cfg = DeConfig::spot(2, 4000);
        let r = de(
            &mut |x: &[f64]| rosenbrock(x),
            &[-5.0; 2],
            &[10.0; 2],
            &cfg,
            &mut rng,
        );
        assert!(r.y < 1e-6, "{r:?}");
        assert!(
            (r.x[0] - 1.0).abs() < 1e-2 && (r.x[1] - 1.0).abs() < 1e-2,
            "{r:?}"
        );
    }

    #[test]
    fn rastrigin_2d_reaches_the_optimum() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let cfg = DeConfig::spot(2, 4000);
        let r = de(
            &mut |x: &[f64]| rastrigin(x),
            &[-5.12; 2],
            &[5.12; 2],
            &cfg,
            &mut rng,
        );
        assert!(r.y < 1e-6, "{r:?}");
    }

    #[test]
    fn batch_and_pointwise_agree_bit_for_bit() {
        let cfg = DeConfig::spot(3, 900);
        let a = de(
            &mut |x: &[f64]| rastrigin(x),
            &[-5.12; 3],
            &[5.12; 3],
            &cfg,
            &mut ChaCha8Rng::seed_from_u64(9),
        );
        let b = de_batch(
            &mut |pts: &[Vec<f64>], out: &mut [f64]| {
                // Evaluate in reverse order: the result must not depend on it.
                for i in (0..pts.len()).rev() {
                    out[i] = rastrigin(&pts[i]);
                }
            },
            &[-5.12; 3],
            &[5.12; 3],
            &cfg,
            &mut ChaCha8Rng::seed_from_u64(9),
        );
        assert_eq!(a, b);
    }
}
