//! Speed benchmark of the surrogate (issue 3): Kriging fit + EI search for n = 30, 60, 150,
//! 300 points in k = 6 dimensions, single-threaded, SPOT's settings (MLE by DE with
//! 200·(k+1) likelihood evaluations; EI search by DE with 400·k = 2,400 surrogate
//! evaluations). Prints fit seconds, predict-10k seconds, EI-search seconds and likelihood
//! evaluations per second, then the fit with the MLE population evaluated in parallel.
//!
//! Run: `cargo bench --bench kriging` (add `-- --quick` for one repetition).
//! Baselines (perf-baselines.md, one core): spotpython fit 0.11 / 0.22 / 4.6 / 40.4 s.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use spotlang::design;
use spotlang::optim::{self, DeConfig};
use spotlang::plan::{Target, VarType};
use spotlang::surrogate::{Kriging, KrigingConfig};
use std::hint::black_box;
use std::time::Instant;

const K: usize = 6;

/// A smooth, anisotropic 6-D test function (Hartmann-like scale of activity per axis).
fn objective(x: &[f64]) -> f64 {
    x.iter()
        .enumerate()
        .map(|(i, v)| (i as f64 + 1.0) * (v - 0.3).powi(2) + 0.2 * (3.0 * v + i as f64).sin())
        .sum()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let reps = if quick { 1 } else { 3 };
    let types = vec![VarType::Numeric; K];
    let lower = vec![0.0; K];
    let upper = vec![1.0; K];
    let mut cfg = KrigingConfig::spot(types.clone());
    cfg.reinterpolate = false; // the Chapter 11 setting
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let probes = design::uniform(&mut rng, &lower, &upper, &types, 10_000);

    println!("Kriging speed, k = {K}, single-threaded unless noted; median of {reps} runs");
    println!(
        "{:>5} {:>10} {:>12} {:>12} {:>14} {:>12} {:>9}",
        "n", "fit s", "predict10k s", "EI-search s", "likelihood/s", "fit par. s", "speedup"
    );
    for n in [30usize, 60, 150, 300] {
        let x = design::lhd(&mut rng, &lower, &upper, &types, n, 10, &[]);
        let y: Vec<f64> = x.iter().map(|p| objective(p)).collect();
        let (mut fit_s, mut pred_s, mut ei_s, mut par_s) = (vec![], vec![], vec![], vec![]);
        let mut evals = 0;
        let mut model = None;
        for r in 0..reps {
            let t = Instant::now();
            let m = Kriging::fit_with(&x, &y, &cfg, &mut ChaCha8Rng::seed_from_u64(r as u64), Some(false))
                .expect("benchmark data are valid");
            fit_s.push(t.elapsed().as_secs_f64());
            evals = m.evaluations();

            let t = Instant::now();
            let mut acc = 0.0;
            for p in &probes {
                let pr = m.predict(p);
                acc += pr.mean + pr.sd;
            }
            black_box(acc);
            pred_s.push(t.elapsed().as_secs_f64());

            let t = Instant::now();
            let de_cfg = DeConfig::spot(K, 400 * K);
            let best = optim::de(
                &mut |p: &[f64]| m.infill(Target::Ei, p),
                &lower,
                &upper,
                &de_cfg,
                &mut ChaCha8Rng::seed_from_u64(100 + r as u64),
            );
            black_box(best);
            ei_s.push(t.elapsed().as_secs_f64());

            let t = Instant::now();
            let mp = Kriging::fit_with(&x, &y, &cfg, &mut ChaCha8Rng::seed_from_u64(r as u64), Some(true))
                .expect("benchmark data are valid");
            par_s.push(t.elapsed().as_secs_f64());
            assert_eq!(mp.neg_ln_like().to_bits(), m.neg_ln_like().to_bits(), "parallel fit differs");
            model = Some(m);
        }
        let m = model.expect("at least one repetition");
        let (f, p, e, q) = (median(fit_s), median(pred_s), median(ei_s), median(par_s));
        println!(
            "{n:>5} {f:>10.4} {p:>12.4} {e:>12.5} {:>14.0} {q:>12.4} {:>8.2}x",
            evals as f64 / f,
            f / q
        );
        println!(
            "      (NegLnLike {:.4}, log10 θ {:?}, log10 λ {:.3}, {} likelihood evaluations)",
            m.neg_ln_like(),
            m.log10_theta().iter().map(|t| (t * 100.0).round() / 100.0).collect::<Vec<_>>(),
            m.log10_lambda(),
            evals
        );
    }
    println!("threads available to rayon: {}", rayon::current_num_threads());
}
