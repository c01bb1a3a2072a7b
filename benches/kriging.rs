//! Speed benchmark of the surrogate: Kriging fit + EI search for n = 30, 60, 150,
//! 300 points in k = 6 dimensions, single-threaded, SPOT's settings (MLE by DE with
//! 200·(k+1) likelihood evaluations; EI search by DE with 400·k = 2,400 surrogate
//! evaluations). Prints fit seconds, predict-10k seconds, EI-search seconds and likelihood
//! evaluations per second, then the fit with the MLE population evaluated in parallel.
//!
//! Run: `cargo bench --bench kriging` (add `-- --quick` for one repetition). It first prints
//! the CPU, the kernel path and the path's FMA peak (`machine.rs`), then the Cholesky alone
//! in GFLOP/s and % of the f64 peak (on the AVX2 path beside its two former builds: the
//! hand-written tile on the unpacked buffer, and the portable tiles).
//! Earlier baseline measurements (spotpython, one core, another session's machine): fit 0.11 / 0.22 / 4.6 / 40.4 s.
//! To measure spotpython beside it in one run (same load; not part of CI), see
//! `benches/baselines/side_by_side.sh` and `benches/baselines/spotpython_kriging.py`.
//! Measured here (thread CPU seconds, median of 3, a 2-core AVX-512 Xeon shared with other
//! work; this machine's thread clock is coarse, a few ms, so small-n figures are rough):
//! fit 0.003 / 0.008 / 0.052 / 0.31 s for n = 30 / 60 / 150 / 300 (4,500 likelihood
//! evaluations per CPU-second at n = 300); with the AVX2 kernels instead (forced, same
//! machine, earlier kernels) 0.81 s at n = 300, with the hand-written AVX2 factorization tile
//! 0.63 s (machine heavily loaded; `benches/README.md`), and with the hand-written AVX2 Ψ
//! kernel as well 0.51 s (load average 9–10). Against those earlier baseline figures that is
//! about 88× at n = 150 and 130× at n = 300; against spotpython measured beside it
//! (`side_by_side.sh`, three runs, `baselines/side_by_side.out.txt`: fit 10.6–11.1 / 48–51 s
//! CPU at n = 150 / 300, its scipy DE running 3,200–3,900 likelihood evaluations per fit)
//! 181–207× and 133–163×, and fit + EI search 268–292× and 207–271×.
//! With the packed AVX2 factorization (a later session, same machine but a measured clock of
//! 4.2–4.4 GHz, load 4.4–6.7; `benches/README.md`): AVX2 path fit 0.072–0.074 / 0.370 s at
//! n = 150 / 300 (the previous AVX2 build beside it 0.081 / 0.42 s), the Cholesky at n = 300 in
//! 178–192 µs, 69–72 % of the path's f64 peak; AVX-512 path 0.038 / 0.22 s; spotpython in the
//! same run 7.15 s at n = 150: 98× (AVX2) and 189× (AVX-512).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use spotlang::design;
use spotlang::optim::{self, DeConfig};
use spotlang::plan::{Target, VarType};
use spotlang::surrogate::{Kriging, KrigingConfig, linalg};
use std::hint::black_box;
use std::time::Instant;

mod machine;
use machine::Machine;

const K: usize = 6;

/// A smooth, anisotropic 6-D test function (Hartmann-like scale of activity per axis).
fn objective(x: &[f64]) -> f64 {
    x.iter()
        .enumerate()
        .map(|(i, v)| (i as f64 + 1.0) * (v - 0.3).powi(2) + 0.2 * (3.0 * v + i as f64).sin())
        .sum()
}

/// CPU time of this thread in seconds (Linux `schedstat`), if available: under a loaded
/// machine it is a steadier figure than wall time for the single-threaded parts.
fn thread_cpu() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// CPU seconds of every thread of the process, by thread id (Linux `schedstat`).
fn threads_cpu() -> std::collections::HashMap<String, f64> {
    let mut out = std::collections::HashMap::new();
    if let Ok(dir) = std::fs::read_dir("/proc/self/task") {
        for e in dir.flatten() {
            let path = e.path().join("schedstat");
            if let Some(ns) = std::fs::read_to_string(path).ok().and_then(|s| {
                s.split_whitespace()
                    .next()
                    .and_then(|v| v.parse::<f64>().ok())
            }) {
                out.insert(e.file_name().to_string_lossy().into_owned(), ns * 1e-9);
            }
        }
    }
    out
}

/// The largest CPU time any one thread spent between two `threads_cpu` readings: on an idle
/// machine with a core per thread, that is the wall time of a parallel section.
fn critical_path(before: &std::collections::HashMap<String, f64>) -> f64 {
    threads_cpu()
        .iter()
        .map(|(t, c)| c - before.get(t).copied().unwrap_or(0.0))
        .fold(0.0, f64::max)
}

/// Runs `f`, returning its result, wall seconds and thread-CPU seconds (NaN if unknown).
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64, f64) {
    let c0 = thread_cpu();
    let t = Instant::now();
    let out = f();
    let wall = t.elapsed().as_secs_f64();
    let cpu = match (c0, thread_cpu()) {
        (Some(a), Some(b)) => b - a,
        _ => f64::NAN,
    };
    (out, wall, cpu)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The Cholesky factorization alone at the likelihood's sizes: GFLOP/s (n³/3 FLOP) by thread
/// CPU time, best of 5 rounds, and as a percentage of the path's f64 peak.
fn bench_cholesky(mach: &Machine) {
    println!("Cholesky of a Kriging correlation matrix (n³/3 FLOP), best of 5 rounds");
    for n in [60usize, 150, 300] {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let types = vec![VarType::Numeric; K];
        let x = design::uniform(&mut rng, &[0.0; K], &[1.0; K], &types, n);
        let mut psi = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let d: f64 = (0..K).map(|l| 3.0 * (x[i][l] - x[j][l]).powi(2)).sum();
                psi[i + j * n] = (-d).exp() + if i == j { 1e-6 } else { 0.0 };
            }
        }
        let mut a = psi.clone();
        let reps = (3e9 / (n * n * n) as f64).ceil() as usize; // ≥ 0.05 s a round
        // Thread CPU seconds per factorization of a fresh copy of Ψ, best of 5 rounds.
        let mut per_call = |factor: &dyn Fn(&mut [f64]) -> bool| {
            let mut best = f64::INFINITY;
            for _ in 0..5 {
                let (_, _, c) = timed(|| {
                    for _ in 0..reps {
                        a.copy_from_slice(&psi);
                        assert!(factor(&mut a), "positive definite");
                    }
                    black_box(&a);
                });
                best = best.min(c / reps as f64);
            }
            best
        };
        let best = per_call(&|a| linalg::cholesky(a, n));
        let gflops = (n * n * n) as f64 / 3.0 / best / 1e9;
        println!(
            "  n = {n:>3}: {:8.1} µs, {gflops:5.1} GFLOP/s = {:4.1} % of the f64 peak",
            best * 1e6,
            mach.pct_f64(gflops)
        );
        if mach.path == spotlang::simd::Path::Avx2Fma {
            type Build = fn(&mut [f64], usize) -> Option<bool>;
            let builds: [(&str, Build); 2] = [
                (
                    "the hand-written tile on the unpacked buffer",
                    linalg::cholesky_unpacked_avx2,
                ),
                ("the portable tiles", linalg::cholesky_former_avx2),
            ];
            for (what, build) in builds {
                let former = per_call(&|a| build(a, n) == Some(true));
                let g = (n * n * n) as f64 / 3.0 / former / 1e9;
                println!(
                    "           the AVX2 path's former build ({what}): {:8.1} µs, {g:5.1} GFLOP/s = {:4.1} %",
                    former * 1e6,
                    mach.pct_f64(g)
                );
            }
        }
    }
}

/// One likelihood evaluation by sections at n = 150 and 300 (k = 6, θ = 2 on every axis,
/// λ = 1e-4): building Ψ, its Cholesky factorization, and the whole evaluation (the solves,
/// log-determinant and the rest are the difference), thread CPU µs, best of 5 rounds. On the
/// AVX2 path Ψ's former build (the portable kernel compiled for AVX2) is timed beside.
fn bench_sections(mach: &Machine) {
    use spotlang::surrogate::likelihood::{self, Distances, Workspace};
    println!("one likelihood evaluation by sections (θ = 2, λ = 1e-4), best of 5 rounds");
    let types = vec![VarType::Numeric; K];
    for n in [150usize, 300] {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let x = design::lhd(&mut rng, &[0.0; K], &[1.0; K], &types, n, 10, &[]);
        let flat: Vec<f64> = x.iter().flatten().copied().collect();
        let y: Vec<f64> = x.iter().map(|p| objective(p)).collect();
        let dist = Distances::new(&flat, n, K, &types);
        let mut ws = Workspace::new(n);
        let theta = [2.0; K];
        let mut params = vec![2f64.log10(); K];
        params.push(-4.0);
        let penval = likelihood::penalty_base(&y);
        let reps = (2e7 / (n * n) as f64).ceil() as usize;
        let mut colsum = vec![0.0; n];
        let best = |f: &mut dyn FnMut()| {
            let mut b = f64::INFINITY;
            for _ in 0..5 {
                let (_, _, c) = timed(|| {
                    for _ in 0..reps {
                        f();
                    }
                });
                b = b.min(c / reps as f64);
            }
            b * 1e6
        };
        let mut psi = vec![0.0; n * n];
        let t_psi = best(&mut || {
            black_box(likelihood::build_psi(
                &dist,
                &theta,
                1e-4,
                &mut psi,
                &mut colsum,
                false,
            ));
        });
        let t_former = (mach.path == spotlang::simd::Path::Avx2Fma).then(|| {
            best(&mut || {
                black_box(likelihood::build_psi_former_avx2(
                    &dist,
                    &theta,
                    1e-4,
                    &mut psi,
                    &mut colsum,
                    false,
                ));
            })
        });
        likelihood::build_psi(&dist, &theta, 1e-4, &mut psi, &mut colsum, false);
        let mut a = psi.clone();
        let t_chol = best(&mut || {
            a.copy_from_slice(&psi);
            assert!(linalg::cholesky(&mut a, n), "positive definite");
        });
        let t_copy = best(&mut || {
            a.copy_from_slice(&psi);
            black_box(&a);
        });
        let t_eval = best(&mut || {
            let l = likelihood::evaluate(&dist, &y, &params, true, penval, &mut ws);
            assert!(l.penalty.is_none(), "no penalty");
        });
        let chol = t_chol - t_copy;
        print!(
            "  n = {n:>3}: evaluation {t_eval:7.1} µs = Ψ {t_psi:6.1} ({:2.0} %) + Cholesky {chol:6.1} ({:2.0} %) + rest {:5.1}",
            100.0 * t_psi / t_eval,
            100.0 * chol / t_eval,
            t_eval - t_psi - chol
        );
        match t_former {
            Some(f) => println!("; Ψ's former AVX2 build {f:6.1} µs"),
            None => println!(),
        }
    }
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let reps = if quick { 1 } else { 3 };
    let mach = Machine::measure();
    mach.print();
    bench_cholesky(&mach);
    bench_sections(&mach);
    let types = vec![VarType::Numeric; K];
    let lower = vec![0.0; K];
    let upper = vec![1.0; K];
    let mut cfg = KrigingConfig::spot(types.clone());
    cfg.reinterpolate = false; // the Chapter 11 setting
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let probes = design::uniform(&mut rng, &lower, &upper, &types, 10_000);

    println!("Kriging speed, k = {K}, single-threaded unless noted; median of {reps} runs");
    println!("wall seconds, and in brackets CPU seconds of the thread (steadier under load);");
    println!("for the parallel fit the bracket is the busiest thread's CPU seconds (its wall time");
    println!("on an idle machine), and seq/par compares CPU seconds sequential vs that");
    println!(
        "{:>5} {:>20} {:>20} {:>20} {:>12} {:>20} {:>9}",
        "n", "fit s", "predict10k s", "EI-search s", "lik./CPU-s", "fit parallel s", "seq/par"
    );
    for n in [30usize, 60, 150, 300] {
        let x = design::lhd(&mut rng, &lower, &upper, &types, n, 10, &[]);
        let y: Vec<f64> = x.iter().map(|p| objective(p)).collect();
        let mut t: [Vec<f64>; 8] = Default::default();
        let mut evals = 0;
        let mut model = None;
        for r in 0..reps {
            let (m, w, c) = timed(|| {
                Kriging::fit_with(
                    &x,
                    &y,
                    &cfg,
                    &mut ChaCha8Rng::seed_from_u64(r as u64),
                    Some(false),
                )
                .expect("benchmark data are valid")
            });
            t[0].push(w);
            t[1].push(c);
            evals = m.evaluations();

            let (_, w, c) = timed(|| {
                let mut acc = 0.0;
                for p in &probes {
                    let pr = m.predict(p);
                    acc += pr.mean + pr.sd;
                }
                black_box(acc)
            });
            t[2].push(w);
            t[3].push(c);

            let (_, w, c) = timed(|| {
                let de_cfg = DeConfig::spot(K, 400 * K);
                black_box(optim::de(
                    &mut |p: &[f64]| m.infill(Target::Ei, p),
                    &lower,
                    &upper,
                    &de_cfg,
                    &mut ChaCha8Rng::seed_from_u64(100 + r as u64),
                ))
            });
            t[4].push(w);
            t[5].push(c);

            // Warm the pool so its threads exist before the reading.
            rayon::broadcast(|_| black_box(0));
            let before = threads_cpu();
            let (mp, w, _) = timed(|| {
                Kriging::fit_with(
                    &x,
                    &y,
                    &cfg,
                    &mut ChaCha8Rng::seed_from_u64(r as u64),
                    Some(true),
                )
                .expect("benchmark data are valid")
            });
            t[6].push(w);
            t[7].push(critical_path(&before));
            assert_eq!(
                mp.neg_ln_like().to_bits(),
                m.neg_ln_like().to_bits(),
                "parallel fit differs"
            );
            model = Some(m);
        }
        let m = model.expect("at least one repetition");
        let v: Vec<f64> = t.into_iter().map(median).collect();
        let cell = |w: f64, c: f64| format!("{w:.4} [{c:.4}]");
        println!(
            "{n:>5} {:>20} {:>20} {:>20} {:>12.0} {:>20} {:>8.2}x",
            cell(v[0], v[1]),
            cell(v[2], v[3]),
            cell(v[4], v[5]),
            evals as f64 / v[1],
            cell(v[6], v[7]),
            v[1] / v[7]
        );
        println!(
            "      (NegLnLike {:.4}, log10 θ {:?}, log10 λ {:.3}, {} likelihood evaluations)",
            m.neg_ln_like(),
            m.log10_theta()
                .iter()
                .map(|t| (t * 100.0).round() / 100.0)
                .collect::<Vec<_>>(),
            m.log10_lambda(),
            evals
        );
    }
    println!(
        "threads available to rayon: {}",
        rayon::current_num_threads()
    );
}
