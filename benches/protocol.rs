//! What the `command` objective costs, and what parallel workers buy.
//!
//! 1. Protocol overhead per evaluation of a no-op Python worker (tests/fixtures/workers/busy.py
//!    with `work = 0`): worker mode (one process, a request/reply round trip per evaluation)
//!    against per-eval mode (a fresh python3 per evaluation).
//! 2. Wall-time speedup of 2 parallel evaluations over 1 for a CPU-bound command (busy.py with
//!    a pure-Python loop), through `exec::evaluate_all` with jobs 1 and 2, workers warmed up
//!    first so process start-up is not counted.
//!
//! Run: `cargo bench --bench protocol` (add `--profile dev` to skip a release build; the
//! figures are dominated by python3 and the operating system, not by spotlang's code).
//! Optional arguments: `quick` for fewer evaluations.

use indexmap::IndexMap;
use spotlang::exec::{self, Task};
use spotlang::objective::command::CommandObjective;
use spotlang::objective::{Context, Objective};
use spotlang::plan::{CommandMode, CommandSpec};
use spotlang::value::{Params, Value};
use std::path::PathBuf;
use std::time::Instant;

/// The interpreter itself: `python3` on PATH may be a version-manager shim (a shell script
/// that costs more to start than Python does), which would swamp the per-eval figure.
fn python() -> String {
    std::process::Command::new("python3")
        .args(["-c", "import sys; print(sys.executable)"])
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "python3".into())
}

fn objective(mode: CommandMode, jobs: usize) -> CommandObjective {
    let spec = CommandSpec {
        argv: vec![python(), "busy.py".into()],
        mode,
        timeout: Some(120.0),
        env: IndexMap::new(),
        cwd: None,
    };
    let ctx = Context {
        spec_dir: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/workers"),
        log_dir: None,
        jobs,
    };
    match CommandObjective::new(&spec, &ctx) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("cannot run the benchmark: {e}");
            std::process::exit(1);
        }
    }
}

fn work(n: i64) -> Params {
    let mut p = Params::new();
    p.insert("work".into(), Value::Int(n));
    p
}

/// Seconds per evaluation over `n` sequential evaluations (after one warm-up).
fn per_eval_seconds(obj: &CommandObjective, n: u64) -> f64 {
    let p = work(0);
    let _ = obj.evaluate(&p, 0);
    let start = Instant::now();
    for s in 1..=n {
        if let Err(e) = obj.evaluate(&p, s) {
            eprintln!("evaluation failed: {e}");
            std::process::exit(1);
        }
    }
    start.elapsed().as_secs_f64() / n as f64
}

/// Wall seconds of `tasks` on `jobs` warm workers, the sum of the evaluations' own seconds
/// (so their ratio is the concurrency achieved, however loaded the machine), and the values.
fn batch_seconds(tasks: &[Task], jobs: usize) -> (f64, f64, Vec<f64>) {
    let obj = objective(CommandMode::Worker, jobs);
    let warm: Vec<Task> = (0..jobs as u64)
        .map(|s| Task {
            params: work(0),
            seed: s,
        })
        .collect();
    let _ = exec::evaluate_all(&obj, &warm, jobs, |_, _| true);
    let start = Instant::now();
    let out = exec::evaluate_all(&obj, tasks, jobs, |_, _| true);
    let secs = start.elapsed().as_secs_f64();
    let busy: f64 = out.iter().flatten().map(|o| o.seconds).sum();
    let ys = out
        .into_iter()
        .map(|o| match o.map(|o| o.result) {
            Some(Ok(e)) => e.y,
            other => {
                eprintln!("evaluation failed: {other:?}");
                std::process::exit(1);
            }
        })
        .collect();
    (secs, busy, ys)
}

/// Baseline for per-eval mode: the same request through a bare `Command` (spawn, write, read
/// to end, wait), so the difference is what spotlang's per-eval machinery adds.
fn bare_spawn_seconds(n: u64) -> f64 {
    use std::io::Write;
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/workers");
    let py = python();
    let start = Instant::now();
    for s in 1..=n {
        let child = std::process::Command::new(&py)
            .arg("busy.py")
            .current_dir(&dir)
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .spawn();
        let Ok(mut child) = child else {
            eprintln!("cannot start {py}");
            std::process::exit(1);
        };
        if let Some(mut stdin) = child.stdin.take() {
            let _ = writeln!(
                stdin,
                "{{\"id\":{s},\"params\":{{\"work\":0}},\"seed\":{s}}}"
            );
        }
        let _ = child.wait_with_output();
    }
    start.elapsed().as_secs_f64() / n as f64
}

/// Baseline for worker mode: the same round trips on one python3 over bare pipes (write a
/// line, read a line, on the calling thread), without spotlang's threads, channels and checks.
fn bare_worker_seconds(n: u64) -> f64 {
    use std::io::{BufRead, Write};
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/workers");
    let child = std::process::Command::new(python())
        .arg("busy.py")
        .current_dir(&dir)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn();
    let Ok(mut child) = child else {
        eprintln!("cannot start python3");
        std::process::exit(1);
    };
    let (Some(mut stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
        std::process::exit(1);
    };
    let mut out = std::io::BufReader::new(stdout);
    let mut line = String::new();
    let mut ask = |s: u64| {
        let _ = writeln!(
            stdin,
            "{{\"id\":{s},\"params\":{{\"work\":0}},\"seed\":{s}}}"
        );
        let _ = stdin.flush();
        line.clear();
        let _ = out.read_line(&mut line);
    };
    ask(0);
    let start = Instant::now();
    for s in 1..=n {
        ask(s);
    }
    let secs = start.elapsed().as_secs_f64() / n as f64;
    let _ = child.kill();
    let _ = child.wait();
    secs
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let (n_worker, n_per_eval, n_tasks) = if quick { (200, 10, 6) } else { (2000, 60, 12) };
    println!("protocol benchmark (python3 workers; wall clock, machine possibly shared)");

    let w = per_eval_seconds(&objective(CommandMode::Worker, 1), n_worker);
    println!(
        "no-op evaluation, worker mode:   {:>9.1} µs per evaluation ({n_worker} evaluations)",
        w * 1e6
    );
    let bare_w = bare_worker_seconds(n_worker);
    println!(
        "bare pipe round trip baseline:   {:>9.1} µs per evaluation ({n_worker} evaluations)",
        bare_w * 1e6
    );
    let pe = per_eval_seconds(&objective(CommandMode::PerEval, 1), n_per_eval);
    println!(
        "no-op evaluation, per-eval mode: {:>9.1} µs per evaluation ({n_per_eval} evaluations)",
        pe * 1e6
    );
    let bare = bare_spawn_seconds(n_per_eval);
    println!(
        "bare spawn+request+wait baseline:{:>9.1} µs per evaluation ({n_per_eval} evaluations)",
        bare * 1e6
    );
    println!("per-eval / worker:               {:>9.1}×", pe / w);

    // About 0.2 s of pure-Python work per evaluation.
    let tasks: Vec<Task> = (0..n_tasks)
        .map(|s| Task {
            params: work(1_000_000),
            seed: s,
        })
        .collect();
    let (t1, b1, y1) = batch_seconds(&tasks, 1);
    let (t2, b2, y2) = batch_seconds(&tasks, 2);
    println!(
        "CPU-bound batch of {n_tasks}: jobs 1 {t1:.2} s, jobs 2 {t2:.2} s, speedup {:.2}× \
         (results identical: {})",
        t1 / t2,
        y1 == y2
    );
    println!(
        "evaluations running at once (sum of evaluation seconds / wall): jobs 1 {:.2}, \
         jobs 2 {:.2}",
        b1 / t1,
        b2 / t2
    );
    println!(
        "available parallelism: {}",
        std::thread::available_parallelism().map_or(0, std::num::NonZero::get)
    );
}
