//! Speed benchmark of the GP surrogate (`model.type = "gp"`, the default profile's model
//! without noise) at the sizes the benchmark suite meets: n = 30 … 250 points, k = 5 and 10.
//!
//! For each size it prints seconds per call (wall time, best of the rounds, one thread):
//! - the inverse of K from its Cholesky factor as the MAP gradient takes it
//!   (`linalg::chol_inverse`: L⁻¹ by blocks of four columns and eight rows, then the lower
//!   triangle of L⁻ᵀL⁻¹) beside, on an AVX2 + FMA machine, the former AVX2 build of the same
//!   bits (one forward sweep per four columns, the portable dot products; `-` elsewhere),
//!   and the same inverse by n solves against L (a forward and a backward sweep per column),
//!   the way the fit formed it before that;
//! - a whole MAP fit from the default start, and its likelihood evaluations;
//! - `L⁻¹ k` per vector, the variance's half of a prediction: as the GP takes it, four
//!   vectors at a time (`linalg::lower_mul`: a product with Z = L⁻¹, formed once per fit),
//!   and two at a time, beside the forward solves against L two at a time
//!   (`linalg::forward2`) that it took before; the ratio is the solves' time over the
//!   products' four at a time;
//! - 4,000 predictions (mean and sd), the size of one proposal's surrogate search at
//!   k = 10 (DE of 200 · k evaluations and the second search as many).
//!
//! Run: `cargo bench --bench gp` (add `-- --quick` for one round of each). It first prints the CPU,
//! its vector features and the kernel path (`machine.rs`); set `SPOTLANG_KERNEL=portable`
//! or `avx2` to time the path another machine takes.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use spotlang::plan::VarType;
use spotlang::surrogate::gp::{Gp, GpConfig, MIN_NOISE};
use spotlang::surrogate::{linalg, matern};
use std::hint::black_box;

mod machine;
use machine::Machine;

/// An anisotropic test function on [0, 1]^k with a few basins.
fn objective(x: &[f64]) -> f64 {
    x.iter()
        .enumerate()
        .map(|(i, v)| (i as f64 + 1.0) * (v - 0.3).powi(2) + 0.2 * (5.0 * v + i as f64).sin())
        .sum()
}

/// Seconds per call of `f`: the best of `rounds` rounds of wall time, each round repeating
/// `f` for at least 50 ms (the thread CPU clock of a virtual machine can tick in
/// milliseconds; the best round is the one the machine's other work disturbed least).
fn time(rounds: usize, mut f: impl FnMut()) -> f64 {
    let t0 = std::time::Instant::now();
    f();
    let once = t0.elapsed().as_secs_f64().max(1e-7);
    let reps = ((0.05 / once).ceil() as usize).max(1);
    (0..rounds)
        .map(|_| {
            let t = std::time::Instant::now();
            for _ in 0..reps {
                f();
            }
            t.elapsed().as_secs_f64() / reps as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let rounds = if quick { 1 } else { 5 };
    // One thread: large prediction batches would otherwise run in parallel.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global();
    Machine::measure().print();
    println!("GP speed, seconds per call, best of {rounds} rounds, one thread");
    println!(
        "{:>3} {:>4} {:>13} {:>13} {:>13} {:>7} {:>10} {:>8} {:>9} {:>9} {:>9} {:>7} {:>15}",
        "k",
        "n",
        "K⁻¹ inverse",
        "K⁻¹ former",
        "K⁻¹ n solves",
        "ratio",
        "MAP fit",
        "evals",
        "Z·k ×4",
        "Z·k ×2",
        "solve ×2",
        "ratio",
        "4000 predicts"
    );
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for k in [5usize, 10] {
        let cfg = GpConfig {
            types: vec![VarType::Numeric; k],
            lower: vec![0.0; k],
            upper: vec![1.0; k],
            noise: false,
            jitter: MIN_NOISE,
        };
        let probes: Vec<Vec<f64>> = (0..4000)
            .map(|_| (0..k).map(|_| rng.random::<f64>()).collect())
            .collect();
        for n in [30usize, 60, 120, 250] {
            let x: Vec<Vec<f64>> = (0..n)
                .map(|_| (0..k).map(|_| rng.random::<f64>()).collect())
                .collect();
            let y: Vec<f64> = x.iter().map(|p| objective(p)).collect();
            let Ok(gp) = Gp::fit(&x, &y, &cfg, None) else {
                println!("{k:>3} {n:>4}  (fit failed)");
                continue;
            };
            // The inverses time alike on any SPD matrix of this size: a Matérn one on the
            // same points (length scale 1/2).
            let mut kmat = vec![0.0; n * n];
            for j in 0..n {
                for i in j..n {
                    let r2: f64 = (0..k).map(|l| (x[i][l] - x[j][l]).powi(2)).sum::<f64>() * 4.0;
                    let r = (5.0 * r2).sqrt();
                    let v = matern::matern_with(r2, r, (-r).exp());
                    kmat[i + j * n] = v;
                    kmat[j + i * n] = v;
                }
                kmat[j + j * n] += MIN_NOISE;
            }
            let mut l = kmat;
            if !linalg::cholesky(&mut l, n) {
                println!("{k:>3} {n:>4}  (K not positive definite)");
                continue;
            }
            let (mut out, mut work) = (vec![0.0; n * n], vec![0.0; n * n]);
            let inv = time(rounds, || {
                linalg::chol_inverse(&l, n, &mut out, &mut work);
                black_box(&out);
            });
            let former = linalg::chol_inverse_former_avx2(&l, n, &mut out, &mut work)
                .map(|()| {
                    time(rounds, || {
                        let _ = linalg::chol_inverse_former_avx2(&l, n, &mut out, &mut work);
                        black_box(&out);
                    })
                })
                .map_or("-".to_string(), |t| format!("{:.1}µs", t * 1e6));
            let solves = time(rounds, || {
                for j in 0..n {
                    let col = &mut out[j * n..(j + 1) * n];
                    col.fill(0.0);
                    col[j] = 1.0;
                    linalg::chol_solve(&l, n, col);
                }
                black_box(&out);
            });
            let (zp, stride) = linalg::padded_factor_inverse(&l, n);
            let k1: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() + 1.0).collect();
            let k2: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos() - 0.5).collect();
            let (mut v1, mut v2) = (vec![0.0; n], vec![0.0; n]);
            let zk = time(rounds, || {
                linalg::lower_mul(&zp, stride, n, [&k1, &k2], [&mut v1, &mut v2]);
                black_box((&v1, &v2));
            });
            let (k3, k4): (Vec<f64>, Vec<f64>) = (
                k1.iter().map(|v| v * 0.5).collect(),
                k2.iter().map(|v| v + 0.25).collect(),
            );
            let (mut v3, mut v4) = (vec![0.0; n], vec![0.0; n]);
            let zk4 = time(rounds, || {
                linalg::lower_mul(
                    &zp,
                    stride,
                    n,
                    [&k1, &k2, &k3, &k4],
                    [&mut v1, &mut v2, &mut v3, &mut v4],
                );
                black_box((&v1, &v2, &v3, &v4));
            });
            let fw = time(rounds, || {
                v1.copy_from_slice(&k1);
                v2.copy_from_slice(&k2);
                linalg::forward2(&l, n, &mut v1, &mut v2);
                black_box((&v1, &v2));
            });
            let mut evals = 0;
            let fit = time(rounds, || {
                if let Ok(g) = Gp::fit(&x, &y, &cfg, None) {
                    evals = g.evaluations();
                    black_box(g);
                }
            });
            let pred = time(rounds, || {
                black_box(gp.predict_many(&probes));
            });
            println!(
                "{k:>3} {n:>4} {:>11.1}µs {former:>13} {:>11.1}µs {:>7.2} {:>9.4}s {evals:>8} {:>7.3}µs {:>7.3}µs {:>7.3}µs {:>7.2} {:>14.4}s",
                inv * 1e6,
                solves * 1e6,
                solves / inv,
                fit,
                zk4 / 4.0 * 1e6,
                zk / 2.0 * 1e6,
                fw / 2.0 * 1e6,
                fw / 2.0 / (zk4 / 4.0),
                pred
            );
        }
    }
}
