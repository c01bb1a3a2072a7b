//! DDPG-on-Pendulum speed and learning figures.
//!
//! `cargo bench --bench ddpg` runs `gemm` (the matrix kernel on the layers' shapes), `steps`
//! (steps/s, s/episode and GFLOP/s at H = 8, 64, 256) and `eval50` (one 50-episode evaluation
//! at the defaults). `cargo bench --bench ddpg -- learning` runs the 10-seed learning check
//! (defaults, 100 episodes; minutes). Name sections to run only those. Single-threaded; the
//! figures move with whatever else the machine runs, so each timing is the best and the median
//! of several repeats.

use spotlang::objective::Objective;
use spotlang::objective::pendulum::DdpgPendulum;
use spotlang::objective::pendulum::agent::{BATCH, Config, Ddpg, flops_per_step};
use spotlang::objective::pendulum::gemm::{View, gemm};
use spotlang::objective::pendulum::layers::Activation;
use spotlang::value::{Params, Value};
use std::hint::black_box;
use std::time::Instant;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn bench_gemm() {
    println!("## gemm (matrixmultiply sgemm), GFLOP/s: best / median of 7 × 200 calls");
    let h = 256;
    let x = vec![0.5f32; BATCH * h];
    let w = vec![0.25f32; h * h];
    let mut out = vec![0.0f32; h * h];
    let shapes: [(&str, usize, usize, usize, bool); 3] = [
        ("forward  x·W     64×256·256×256", BATCH, h, h, false),
        ("weights  xᵀ·dz   256×64·64×256", h, BATCH, h, true),
        ("inputs   dz·Wᵀ   64×256·256×256", BATCH, h, h, false),
    ];
    for (name, m, k, n, xt) in shapes {
        let mut rates = Vec::new();
        for _ in 0..7 {
            let t = Instant::now();
            for _ in 0..200 {
                let a = if xt {
                    View::transposed(&x, h)
                } else {
                    View::rows(&x, k)
                };
                let b = if name.starts_with("inputs") {
                    View::transposed(&w, n)
                } else {
                    View::rows(&w, n)
                };
                gemm(m, k, n, a, b, &mut out, n, false);
                black_box(&out);
            }
            rates.push(200.0 * 2.0 * (m * k * n) as f64 / t.elapsed().as_secs_f64() / 1e9);
        }
        let best = rates.iter().cloned().fold(0.0, f64::max);
        println!("{name}: {best:6.1} / {:6.1}", median(&mut rates));
    }
}

fn bench_steps() {
    println!(
        "## training steps (one env step = policy forward + critic and actor update at batch 64)"
    );
    println!("H    act    s/episode(best)  s/episode(median)  steps/s(best)  GFLOP/s(best)");
    for (h, act, episodes) in [
        (8, Activation::Relu, 10),
        (64, Activation::Relu, 6),
        (64, Activation::Swish, 4),
        (256, Activation::Relu, 4),
    ] {
        let cfg = Config {
            num_hidden: h,
            activation: act,
            ..Config::default()
        };
        let mut agent = Ddpg::new(cfg, 1);
        black_box(agent.episode()); // warm-up
        let mut secs = Vec::new();
        for _ in 0..episodes {
            let t = Instant::now();
            black_box(agent.episode());
            secs.push(t.elapsed().as_secs_f64());
        }
        let best = secs.iter().cloned().fold(f64::INFINITY, f64::min);
        let med = median(&mut secs);
        let steps = 200.0 / best;
        println!(
            "{h:<4} {:<6} {best:15.4}  {med:17.4}  {steps:13.0}  {:13.1}",
            format!("{act:?}").to_lowercase(),
            flops_per_step(h) * steps / 1e9
        );
    }
}

fn bench_eval50() {
    println!("## one evaluation at the defaults, max_episodes = 50, seed 1");
    let mut p = Params::new();
    p.insert("max_episodes".into(), Value::Int(50));
    let t = Instant::now();
    match DdpgPendulum.evaluate(&p, 1) {
        Ok(e) => println!("objective {:.2} in {:.2} s", e.y, t.elapsed().as_secs_f64()),
        Err(e) => println!("failed: {e}"),
    }
}

fn bench_learning() {
    println!("## learning check: defaults, 100 episodes, seeds 1-10");
    println!("(book: 183.62 ± 37.49; Keras here: 187.76 ± 30.65)");
    let mut values = Vec::new();
    let t = Instant::now();
    for seed in 1..=10 {
        match DdpgPendulum.evaluate(&Params::new(), seed) {
            Ok(e) => {
                println!("seed {seed:2}: {:.2}", e.y);
                values.push(e.y);
            }
            Err(e) => println!("seed {seed:2}: failed: {e}"),
        }
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    println!(
        "mean {mean:.2} sd {sd:.2} (n = {n}) in {:.1} s",
        t.elapsed().as_secs_f64()
    );
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let wants = |name: &str| args.is_empty() || args.iter().any(|a| a == name);
    if wants("gemm") {
        bench_gemm();
    }
    if wants("steps") {
        bench_steps();
    }
    if wants("eval50") {
        bench_eval50();
    }
    if args.iter().any(|a| a == "learning") {
        bench_learning();
    }
}
