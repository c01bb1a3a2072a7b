//! DDPG-on-Pendulum speed and learning figures.
//!
//! `cargo bench --bench ddpg` runs `gemm` (the matrix kernel on the layers' shapes), `steps`
//! (steps/s, s/episode and GFLOP/s at H = 8, 64, 256) and `eval50` (one 50-episode evaluation
//! at the defaults). `cargo bench --bench ddpg -- learning` runs the 10-seed learning check
//! (defaults, 100 episodes; minutes). Name sections to run only those. Single-threaded; the
//! figures move with whatever else the machine runs, so each timing is the best and the median
//! of several repeats. Every run first prints the CPU, its features, the kernel path taken
//! (`SPOTLANG_KERNEL=avx2` or `portable` times another machine's path) and that path's FMA
//! peak from a measured clock (`benches/machine.rs`); GFLOP/s figures are also given as a
//! percentage of it.

use spotlang::objective::Objective;
use spotlang::objective::pendulum::DdpgPendulum;
use spotlang::objective::pendulum::agent::{BATCH, Config, Ddpg, flops_per_step};
use spotlang::objective::pendulum::denormal::FlushDenormals;
use spotlang::objective::pendulum::gemm::{Kernel, View, gemm, gemm_former_avx2, kernel, padded};
use spotlang::objective::pendulum::layers::Activation;
use spotlang::value::{Params, Value};
use std::hint::black_box;
use std::time::Instant;

mod machine;
use machine::Machine;

/// CPU time of this thread in seconds (Linux `schedstat`), so that the figures say what a
/// core spent on the work, not how long the shared machine made it wait; `None` elsewhere.
fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns / 1e9)
}

/// A stopwatch for both clocks.
struct Clock {
    wall: Instant,
    cpu: Option<f64>,
}

impl Clock {
    fn start() -> Clock {
        Clock {
            wall: Instant::now(),
            cpu: cpu_seconds(),
        }
    }

    /// (wall, cpu) seconds since start; cpu falls back to wall.
    fn read(&self) -> (f64, f64) {
        let wall = self.wall.elapsed().as_secs_f64();
        let cpu = match (self.cpu, cpu_seconds()) {
            (Some(a), Some(b)) => b - a,
            _ => wall,
        };
        (wall, cpu)
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// GFLOP/s of `f` (2·m·k·n FLOP per call) by CPU time: best and median of 7 rounds of
/// 2,000 calls (≥ 0.1 s each: the thread CPU clock ticks in milliseconds here).
fn rate(flop: f64, mut f: impl FnMut()) -> (f64, f64) {
    let mut rates = Vec::new();
    for _ in 0..7 {
        let t = Clock::start();
        for _ in 0..2000 {
            f();
        }
        rates.push(2000.0 * flop / t.read().1 / 1e9);
    }
    let best = rates.iter().copied().fold(0.0, f64::max);
    (best, median(&mut rates))
}

fn bench_gemm(mach: &Machine) {
    println!(
        "## gemm on the H = 256 layer shapes, GFLOP/s (CPU time) best / median of 7 × 2,000 calls, best as % of the path's f32 peak"
    );
    println!(
        "(kernel: {:?}; matrixmultiply's sgemm for comparison, which allocates per call and picks its own kernel by CPU detection, ignoring SPOTLANG_KERNEL)",
        kernel()
    );
    let (h, b) = (256, BATCH);
    let w: Vec<f32> = (0..h * h).map(|i| (i as f32 * 0.1).sin()).collect();
    let xt: Vec<f32> = (0..h * b).map(|i| (i as f32 * 0.3).cos()).collect();
    // dz batch-major, with the padded row stride the layers use
    let ld = padded(h);
    let dz: Vec<f32> = (0..ld * b).map(|i| (i as f32 * 0.7).sin()).collect();
    let mut out = vec![0.0f32; h * h];
    let flop = 2.0 * (h * h * b) as f64;
    // (name, m, k, n, A, B, row stride of B); element (i, l) of A is A.data[i·rs + l·cs]
    type Case<'a> = (&'a str, usize, usize, usize, View<'a>, &'a [f32], usize);
    let cases: [Case; 3] = [
        (
            "forward  zᵀ = Wᵀ·xᵀ  (256×256·256×64)",
            h,
            h,
            b,
            View::transposed(&w, h),
            &xt,
            b,
        ),
        (
            "weights  dW = x·dz   (256×64·64×256)",
            h,
            b,
            h,
            View::rows(&xt, b),
            &dz,
            ld,
        ),
        (
            "inputs   dxᵀ = W·dzᵀ (256×256·256×64)",
            h,
            h,
            b,
            View::rows(&w, h),
            &xt,
            b,
        ),
    ];
    for (name, m, k, n, a, bm, ldb) in cases {
        let ours = rate(flop, || {
            gemm(m, k, n, a, bm, ldb, &mut out, n, false);
            black_box(&out);
        });
        let mm = rate(flop, || {
            // SAFETY: the same in-bounds shapes as the call above.
            unsafe {
                matrixmultiply::sgemm(
                    m,
                    k,
                    n,
                    1.0,
                    a.data.as_ptr(),
                    a.rs as isize,
                    a.cs as isize,
                    bm.as_ptr(),
                    ldb as isize,
                    1,
                    0.0,
                    out.as_mut_ptr(),
                    n as isize,
                    1,
                );
            }
            black_box(&out);
        });
        if kernel() == Kernel::Avx2Fma {
            let former = rate(flop, || {
                gemm_former_avx2(m, k, n, a, bm, ldb, &mut out, n, false);
                black_box(&out);
            });
            println!(
                "{name}: the AVX2 path's former kernel (portable tiles built for AVX2) {:6.1} / {:6.1} ({:4.1} %)",
                former.0,
                former.1,
                mach.pct_f32(former.0)
            );
        }
        println!(
            "{name}: ours {:6.1} / {:6.1} ({:4.1} %)   matrixmultiply {:6.1} / {:6.1} ({:4.1} %)",
            ours.0,
            ours.1,
            mach.pct_f32(ours.0),
            mm.0,
            mm.1,
            mach.pct_f32(mm.0)
        );
    }
}

fn bench_steps(mach: &Machine) {
    println!(
        "## training steps (one env step = policy forward + critic and actor update at batch 64)"
    );
    println!(
        "s/episode by CPU time (best, median of 5 rounds) and by wall clock (best); steps/s and GFLOP/s from the best CPU time"
    );
    println!("(each round runs enough episodes for ≥ 0.2 s: the CPU clock ticks in milliseconds)");
    println!("H    act     cpu best  cpu median  wall best  steps/s  GFLOP/s  % of peak");
    for (h, act, per_round) in [
        (8, Activation::Relu, 50),
        (64, Activation::Relu, 10),
        (64, Activation::Swish, 8),
        (256, Activation::Relu, 1),
        (256, Activation::Swish, 1),
    ] {
        let cfg = Config {
            num_hidden: h,
            activation: act,
            ..Config::default()
        };
        let mut agent = Ddpg::new(cfg, 1);
        // as `Ddpg::train` runs (the objective's configuration)
        let _ftz = FlushDenormals::new();
        black_box(agent.episode()); // warm-up
        let (mut cpu, mut wall) = (Vec::new(), Vec::new());
        for _ in 0..5 {
            let t = Clock::start();
            for _ in 0..per_round {
                black_box(agent.episode());
            }
            let (w, c) = t.read();
            wall.push(w / per_round as f64);
            cpu.push(c / per_round as f64);
        }
        let best = cpu.iter().copied().fold(f64::INFINITY, f64::min);
        let wall_best = wall.iter().copied().fold(f64::INFINITY, f64::min);
        let med = median(&mut cpu);
        let steps = 200.0 / best;
        let gflops = flops_per_step(h) * steps / 1e9;
        println!(
            "{h:<4} {:<7} {best:8.4}  {med:10.4}  {wall_best:9.4}  {steps:7.0}  {gflops:7.1}  {:8.1}",
            format!("{act:?}").to_lowercase(),
            mach.pct_f32(gflops)
        );
    }
}

fn bench_eval50() {
    println!("## one evaluation at the defaults, max_episodes = 50, seed 1");
    let mut p = Params::new();
    p.insert("max_episodes".into(), Value::Int(50));
    let t = Clock::start();
    match DdpgPendulum.evaluate(&p, 1) {
        Ok(e) => {
            let (wall, cpu) = t.read();
            println!("objective {:.2} in {cpu:.2} s CPU ({wall:.2} s wall)", e.y);
        }
        Err(e) => println!("failed: {e}"),
    }
}

fn bench_learning() {
    println!("## learning check: defaults, 100 episodes, seeds 1-10");
    println!("(book: 183.62 ± 37.49; Keras here: 187.76 ± 30.65)");
    let mut values = Vec::new();
    let t = Clock::start();
    for seed in 1..=10 {
        match DdpgPendulum.evaluate(&Params::new(), seed) {
            Ok(e) => {
                println!("seed {seed:2}: {:.4}", e.y);
                values.push(e.y);
            }
            Err(e) => println!("seed {seed:2}: failed: {e}"),
        }
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let (wall, cpu) = t.read();
    println!("mean {mean:.2} sd {sd:.2} (n = {n}) in {cpu:.1} s CPU ({wall:.1} s wall)");
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let wants = |name: &str| args.is_empty() || args.iter().any(|a| a == name);
    let mach = Machine::measure();
    mach.print();
    if wants("gemm") {
        bench_gemm(&mach);
    }
    if wants("steps") {
        bench_steps(&mach);
    }
    if wants("eval50") {
        bench_eval50();
    }
    if args.iter().any(|a| a == "learning") {
        bench_learning();
    }
}
