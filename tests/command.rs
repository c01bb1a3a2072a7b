//! The `command` objective against real python3 subprocesses: a correct worker, one worker per
//! fault (tests/fixtures/workers/), both modes, pools, logs, and the build-time diagnostics.

use indexmap::IndexMap;
use spotlang::exec::{self, Outcome, Task};
use spotlang::journal::{self, Phase, Record, Status};
use spotlang::objective::command::{self, CommandObjective};
use spotlang::objective::{BuildError, Context, EvalError, Evaluation, Objective};
use spotlang::plan::*;
use spotlang::value::{Params, Value};
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/workers")
}

/// The interpreter behind `python3`: on PATH it may be a version-manager shim, a shell script
/// that takes longer to start than Python itself and would slow every test down.
fn python() -> &'static str {
    static PYTHON: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    PYTHON.get_or_init(|| {
        std::process::Command::new("python3")
            .args(["-c", "import sys; print(sys.executable)"])
            .output()
            .ok()
            .and_then(|o| String::from_utf8(o.stdout).ok())
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| "python3".into())
    })
}

/// A spec; a leading `python3` is replaced by [`python`] (the registry test keeps the bare
/// name, to cover the PATH lookup).
fn spec(argv: &[&str], mode: CommandMode, timeout: Option<f64>) -> CommandSpec {
    CommandSpec {
        argv: argv
            .iter()
            .enumerate()
            .map(|(i, s)| match (i, *s) {
                (0, "python3") => python().to_string(),
                _ => s.to_string(),
            })
            .collect(),
        mode,
        timeout,
        env: IndexMap::new(),
        cwd: None,
    }
}

fn ctx(jobs: usize) -> Context {
    Context {
        spec_dir: fixtures(),
        log_dir: None,
        jobs,
    }
}

fn worker(script: &str, timeout: Option<f64>) -> CommandObjective {
    CommandObjective::new(
        &spec(&["python3", script], CommandMode::Worker, timeout),
        &ctx(1),
    )
    .expect("python3 and the fixtures exist")
}

use crate::support::params;

/// What tests/fixtures/workers/common.py computes, in the same order of operations.
fn expected(x: f64, n: i64, act: &str, seed: u64) -> f64 {
    x * x + n as f64 + act.len() as f64 + seed as f64 / 1000.0
}

fn info_field(e: &Evaluation, key: &str) -> u64 {
    e.info
        .as_ref()
        .and_then(|i| i.get(key))
        .and_then(serde_json::Value::as_u64)
        .expect("the fixture's info has pid and count")
}

/// Seeds 1, 2, 3 in turn; the fault fixtures misbehave on seed 2 only.
fn three(obj: &CommandObjective) -> Vec<Result<Evaluation, EvalError>> {
    let p = params(1.5, 3, "relu");
    (1..=3).map(|s| obj.evaluate(&p, s)).collect()
}

fn failure(r: &Result<Evaluation, EvalError>) -> String {
    match r {
        Err(e) => e.to_string(),
        Ok(e) => panic!("expected a failure, got {e:?}"),
    }
}

fn assert_ok(r: &Result<Evaluation, EvalError>, seed: u64) -> Evaluation {
    match r {
        Ok(e) => {
            assert_eq!(e.y, expected(1.5, 3, "relu", seed));
            e.clone()
        }
        Err(e) => panic!("seed {seed} failed: {e}"),
    }
}

#[test]
fn worker_answers_many_requests_from_one_process() {
    let obj = worker("good.py", Some(30.0));
    let r = three(&obj);
    let e: Vec<Evaluation> = (0..3).map(|i| assert_ok(&r[i], i as u64 + 1)).collect();
    assert_eq!(obj.processes_started(), 1);
    assert_eq!(info_field(&e[0], "pid"), info_field(&e[2], "pid"));
    assert_eq!(
        e.iter().map(|e| info_field(e, "count")).collect::<Vec<_>>(),
        [1, 2, 3]
    );
}

#[test]
fn error_reply_is_a_failure_and_keeps_the_worker() {
    let obj = worker("good.py", None);
    let bad = obj.evaluate(&params(-1.0, 0, "a"), 1);
    assert_eq!(failure(&bad), "program reported an error: x must be >= 0");
    let good = obj.evaluate(&params(1.5, 3, "relu"), 4);
    assert_eq!(assert_ok(&good, 4).info.as_ref().unwrap()["count"], 2);
    assert_eq!(obj.processes_started(), 1);
}

/// Seed 1 and 3 succeed; seed 2's failure names the fault; `restarts` says whether a new
/// process had to answer seed 3.
fn check_fault(obj: &CommandObjective, restarts: bool) -> String {
    let r = three(obj);
    assert_ok(&r[0], 1);
    assert_ok(&r[2], 3);
    assert_eq!(obj.processes_started(), if restarts { 2 } else { 1 });
    failure(&r[1])
}

#[test]
fn crash_reports_exit_status_and_stderr_then_restarts() {
    let why = check_fault(&worker("crash.py", Some(30.0)), true);
    assert!(
        why.starts_with("program crashed (exit status 1) before replying"),
        "{why}"
    );
    assert!(
        why.contains("RuntimeError: simulated crash in the training loop"),
        "{why}"
    );
}

#[cfg(unix)]
#[test]
fn death_by_signal_is_named() {
    let obj = CommandObjective::new(
        &spec(
            &["python3", "crash.py", "signal"],
            CommandMode::Worker,
            None,
        ),
        &ctx(1),
    )
    .unwrap();
    let why = check_fault(&obj, true);
    assert!(
        why.starts_with("program crashed (killed by signal 9, SIGKILL) before replying"),
        "{why}"
    );
}

#[test]
fn early_exit_is_named_then_restarts() {
    let why = check_fault(&worker("exit_early.py", None), true);
    assert!(
        why.starts_with("program exited early (exit status 0) without replying"),
        "{why}"
    );
}

#[test]
fn garbage_is_quoted_then_restarts() {
    let why = check_fault(&worker("garbage.py", None), true);
    assert!(
        why.starts_with("garbage on stdout (not a JSON line): \"Epoch 1/10 - loss: 0.4312 ==="),
        "{why}"
    );
    assert!(why.len() < 300, "the quote is truncated: {why}");
}

#[test]
fn wrong_id_is_named_then_restarts() {
    let why = check_fault(&worker("wrong_id.py", None), true);
    assert_eq!(why, "reply to the wrong id");
}

#[test]
fn nan_is_named_and_keeps_the_worker() {
    let why = check_fault(&worker("nan.py", None), false);
    assert_eq!(why, "y is NaN; a finite number was expected");
}

#[test]
fn timeout_kills_and_restarts() {
    // The timeout includes a fresh worker's start-up, so it leaves room for a loaded machine.
    let obj = worker("slow.py", Some(5.0));
    let start = Instant::now();
    let why = check_fault(&obj, true);
    assert_eq!(why, "timed out after 5 s");
    // One timeout (5 s) plus two python start-ups; a hang would take 60 s.
    assert!(start.elapsed() < Duration::from_secs(20));
}

#[cfg(target_os = "linux")]
fn alive(pid: &str) -> bool {
    // A zombie still has a /proc entry; its state letter is Z.
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| !s.contains(") Z "))
}

#[cfg(target_os = "linux")]
fn wait_for_file(path: &std::path::Path) -> String {
    let start = Instant::now();
    loop {
        if let Ok(s) = std::fs::read_to_string(path) {
            return s;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "no pid file");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A program that never reads stdin, sent a request far larger than a pipe buffer: the write
/// must not block the caller, the timeout must fire, and the process must be gone.
#[cfg(target_os = "linux")]
#[test]
fn deaf_worker_times_out_without_blocking_and_is_killed() {
    let dir = tempfile::tempdir().unwrap();
    let pid_file = dir.path().join("pid");
    // Long enough for python to start and write its pid under a fully loaded test machine.
    let mut s = spec(&["python3", "deaf.py"], CommandMode::Worker, Some(6.0));
    s.env
        .insert("DEAF_PID_FILE".into(), pid_file.display().to_string());
    let obj = CommandObjective::new(&s, &ctx(1)).unwrap();
    let mut p = params(1.0, 1, "x");
    p.insert("blob".into(), Value::Str("z".repeat(1 << 20)));
    let start = Instant::now();
    let r = obj.evaluate(&p, 1);
    assert_eq!(failure(&r), "timed out after 6 s");
    assert!(start.elapsed() < Duration::from_secs(20));
    let pid = wait_for_file(&pid_file);
    assert!(!alive(pid.trim()), "deaf worker {pid} still running");
    // Not even a zombie: the worker was our child, and it was reaped.
    assert!(
        !std::path::Path::new(&format!("/proc/{}", pid.trim())).exists(),
        "deaf worker {pid} left a zombie"
    );
}

/// A shell wrapper whose python child hangs: the timeout kills the whole process group.
#[cfg(target_os = "linux")]
#[test]
fn timeout_kills_the_programs_children_too() {
    let dir = tempfile::tempdir().unwrap();
    let pid_file = dir.path().join("pid");
    // The timeout must leave the grandchild time to start and write its pid even when the
    // test suite loads both cores (a 1 s limit lost that race in CI-like conditions).
    let mut s = spec(&["./wrapper.sh"], CommandMode::PerEval, Some(8.0));
    s.env
        .insert("DEAF_PID_FILE".into(), pid_file.display().to_string());
    let obj = CommandObjective::new(&s, &ctx(1)).unwrap();
    let r = obj.evaluate(&params(1.0, 1, "x"), 1);
    assert_eq!(failure(&r), "timed out after 8 s");
    let pid = wait_for_file(&pid_file);
    let start = Instant::now();
    while alive(pid.trim()) && start.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(!alive(pid.trim()), "grandchild {pid} survived the timeout");
}

#[test]
fn per_eval_starts_one_process_per_request() {
    let obj = CommandObjective::new(
        &spec(&["python3", "good.py"], CommandMode::PerEval, Some(30.0)),
        &ctx(1),
    )
    .unwrap();
    let r = three(&obj);
    let e: Vec<Evaluation> = (0..3).map(|i| assert_ok(&r[i], i as u64 + 1)).collect();
    assert_eq!(obj.processes_started(), 3);
    assert!(e.iter().all(|e| info_field(e, "count") == 1));
}

#[test]
fn per_eval_faults_are_named_too() {
    let obj = CommandObjective::new(
        &spec(&["python3", "chaos.py"], CommandMode::PerEval, Some(5.0)),
        &ctx(1),
    )
    .unwrap();
    let p = params(1.5, 3, "relu");
    assert!(failure(&obj.evaluate(&p, 1)).starts_with("program crashed (exit status 1)"));
    assert!(failure(&obj.evaluate(&p, 2)).starts_with("program exited early (exit status 0)"));
    assert_eq!(failure(&obj.evaluate(&p, 6)), "timed out after 5 s");
    assert_ok(&obj.evaluate(&p, 8), 8);
}

#[test]
fn stderr_goes_to_one_log_per_worker_slot() {
    let dir = tempfile::tempdir().unwrap();
    let logs = dir.path().join("logs");
    let c = Context {
        log_dir: Some(logs.clone()),
        ..ctx(1)
    };
    let obj = CommandObjective::new(
        &spec(&["python3", "crash.py"], CommandMode::Worker, None),
        &c,
    )
    .unwrap();
    let _ = three(&obj);
    drop(obj);
    let names: Vec<String> = std::fs::read_dir(&logs)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["worker-1.stderr"]);
    let log = std::fs::read_to_string(logs.join("worker-1.stderr")).unwrap();
    for needle in [
        "== spotlang: request 1 (seed 1) ==",
        "request 2 seed 2",
        "RuntimeError: simulated crash in the training loop",
        "== spotlang: request 2 failed: program crashed (exit status 1) before replying",
        "== spotlang: request 3 (seed 3) ==",
    ] {
        assert!(log.contains(needle), "log lacks {needle:?}:\n{log}");
    }
    assert_eq!(log.matches("started ==").count(), 2, "{log}");
}

#[test]
fn env_and_cwd_reach_the_program() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("work")).unwrap();
    let script = "import json, os, sys\n\
        for line in sys.stdin:\n\
        \x20   r = json.loads(line)\n\
        \x20   y = float(os.environ['OFFSET']) + len(os.listdir('.')) + int(os.environ['SPOTLANG_WORKER'])\n\
        \x20   print(json.dumps({'id': r['id'], 'y': y}), flush=True)\n";
    std::fs::write(dir.path().join("env.py"), script).unwrap();
    std::fs::write(dir.path().join("work/a"), "").unwrap();
    std::fs::write(dir.path().join("work/b"), "").unwrap();
    let mut s = spec(&["python3", "../env.py"], CommandMode::Worker, Some(30.0));
    s.env.insert("OFFSET".into(), "10".into());
    s.cwd = Some("work".into());
    let c = Context {
        spec_dir: dir.path().to_path_buf(),
        ..ctx(1)
    };
    let obj = CommandObjective::new(&s, &c).unwrap();
    assert_eq!(
        obj.evaluate(&params(0.0, 0, ""), 1),
        Ok(Evaluation::value(13.0))
    );
}

fn tasks(n: u64) -> Vec<Task> {
    (0..n)
        .map(|s| Task {
            params: params(s as f64 / 4.0, s as i64 % 3, "tanh"),
            seed: 100 + s,
        })
        .collect()
}

fn results(out: Vec<Option<Outcome>>) -> Vec<Result<f64, EvalError>> {
    out.into_iter()
        .map(|o| o.expect("every task ran").result.map(|e| e.y))
        .collect()
}

#[test]
fn jobs_1_and_3_give_identical_results() {
    let t = tasks(12);
    let run = |jobs: usize, mode: CommandMode| {
        let obj =
            CommandObjective::new(&spec(&["python3", "good.py"], mode, None), &ctx(jobs)).unwrap();
        let r = results(exec::evaluate_all(&obj, &t, jobs, |_, _| true));
        (r, obj.processes_started())
    };
    let (one, started_one) = run(1, CommandMode::Worker);
    let (three, started_three) = run(3, CommandMode::Worker);
    assert_eq!(one, three);
    assert_eq!(started_one, 1);
    assert!((1..=3).contains(&started_three), "{started_three}");
    for (i, r) in one.iter().enumerate() {
        let s = i as u64;
        assert_eq!(
            r,
            &Ok(expected(s as f64 / 4.0, s as i64 % 3, "tanh", 100 + s))
        );
    }
    let (per_eval, started) = run(3, CommandMode::PerEval);
    assert_eq!(per_eval, one);
    assert_eq!(started, 12);
}

/// What an engine does with a batch: evaluate it on several workers and journal each outcome
/// as it arrives. Every fault becomes a failed record with its reason; every other evaluation
/// is there with its value; the journal is the same for 1 and 3 jobs.
#[test]
fn faults_never_lose_a_finished_evaluation() {
    // Seeds 0..=12: every fault once (6 is the timeout), some twice, five good ones.
    let t: Vec<Task> = (0..13)
        .map(|s| Task {
            params: params(1.5, 3, "relu"),
            seed: s,
        })
        .collect();
    let journal_for = |jobs: usize| {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("journal.jsonl");
        let mut w = journal::Writer::open(&path).unwrap();
        let obj = CommandObjective::new(
            &spec(&["python3", "chaos.py"], CommandMode::Worker, Some(5.0)),
            &ctx(jobs),
        )
        .unwrap();
        exec::evaluate_all(&obj, &t, jobs, |i, o| {
            let (y, status, error) = match &o.result {
                Ok(e) => (Some(e.y), Status::Ok, None),
                Err(e) => (None, Status::Failed, Some(e.to_string())),
            };
            w.append(&Record {
                eval: i,
                phase: Phase::Tune,
                iteration: 0,
                config: None,
                x: vec![],
                params: t[i].params.clone(),
                seed: t[i].seed,
                y,
                status,
                error,
                seconds: 0.0,
                info: None,
            })
            .unwrap();
            true
        });
        journal::read(&path).unwrap()
    };
    let recs = journal_for(1);
    assert_eq!(recs.len(), 13);
    for r in &recs {
        let err = r.error.as_deref().unwrap_or("");
        let want = match r.seed % 10 {
            1 => "program crashed (exit status 1) before replying",
            2 => "program exited early (exit status 0)",
            3 => "garbage on stdout (not a JSON line): \"this is not json\"",
            4 => "reply to the wrong id",
            5 => "y is NaN",
            6 => "timed out after 5 s",
            7 => "program reported an error: chaos error reply",
            _ => {
                assert_eq!(r.status, Status::Ok, "seed {}: {err}", r.seed);
                assert_eq!(r.y, Some(expected(1.5, 3, "relu", r.seed)));
                continue;
            }
        };
        assert_eq!(r.status, Status::Failed, "seed {}", r.seed);
        assert_eq!(r.y, None);
        assert!(err.starts_with(want), "seed {}: {err}", r.seed);
    }
    // Reasons hold no request ids, so the journal does not depend on the number of jobs;
    // only the quoted stderr tails do here, because the fixture logs its pid.
    let strip = |v: Vec<Record>| {
        v.into_iter()
            .map(|r| {
                let e = r
                    .error
                    .map(|e| e.split("; last stderr").next().unwrap_or("").to_string());
                (r.eval, r.seed, r.y, r.status, e)
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(strip(journal_for(3)), strip(recs));
}

fn bare_plan(command: Option<CommandSpec>) -> Plan {
    let mut plan = spotlang::engine::box_plan(command::NAME, &[], &[], 1);
    plan.experiment.command = command;
    plan
}

fn build_error(command: Option<CommandSpec>) -> String {
    match spotlang::objective::build(&bare_plan(command), &ctx(1)) {
        Err(e @ BuildError::Unavailable { .. }) => e.to_string(),
        Err(e) => panic!("unexpected {e}"),
        Ok(_) => panic!("built"),
    }
}

#[test]
fn build_through_the_registry_evaluates() {
    let plan = bare_plan(Some(spec(
        &["python3", "good.py"],
        CommandMode::Worker,
        None,
    )));
    let obj = spotlang::objective::build(&plan, &ctx(1)).unwrap();
    for (seed, count) in [(9, 1), (10, 2)] {
        let e = obj.evaluate(&params(1.5, 3, "relu"), seed).unwrap();
        assert_eq!(e.y, expected(1.5, 3, "relu", seed));
        assert_eq!(e.info.unwrap()["count"], count);
    }
}

#[test]
fn missing_or_unrunnable_programs_fail_before_any_evaluation() {
    let e = build_error(None);
    assert!(e.contains("no [objective] table"), "{e}");
    let e = build_error(Some(spec(&[], CommandMode::Worker, None)));
    assert_eq!(e, "objective `command` cannot start: `command` is empty");
    let e = build_error(Some(spec(&["no-such-python-9"], CommandMode::Worker, None)));
    assert_eq!(
        e,
        "objective `command` cannot start: `no-such-python-9` was not found on PATH"
    );
    let e = build_error(Some(spec(&["./missing.sh"], CommandMode::Worker, None)));
    assert!(e.contains("`./missing.sh` does not exist"), "{e}");
    let e = build_error(Some(spec(&["./good.py"], CommandMode::Worker, None)));
    assert!(e.contains("`./good.py` is not executable"), "{e}");
    let e = build_error(Some(spec(
        &["python3", "x.py"],
        CommandMode::Worker,
        Some(0.0),
    )));
    assert!(e.contains("`timeout` must be a positive number"), "{e}");
    let mut s = spec(&["python3", "x.py"], CommandMode::Worker, None);
    s.cwd = Some("no-such-dir".into());
    let e = build_error(Some(s));
    assert!(e.contains("working directory"), "{e}");
}

/// examples/python/spotlang_worker.py, run as the glue of a user file and as `MODULE:FUNCTION`.
fn helper_objectives() -> Vec<CommandObjective> {
    let argvs: [&[&str]; 2] = [
        &["python3", "helper_fn.py"],
        &[
            "python3",
            "../../../examples/python/spotlang_worker.py",
            "helper_fn:objective",
        ],
    ];
    argvs
        .iter()
        .map(|a| CommandObjective::new(&spec(a, CommandMode::Worker, Some(30.0)), &ctx(1)).unwrap())
        .collect()
}

#[test]
fn python_helper_serves_a_function_and_shields_stdout() {
    for obj in helper_objectives() {
        let p = params(1.5, 3, "relu");
        // The function prints to stdout from Python and on fd 1: neither reaches the protocol.
        assert_eq!(
            obj.evaluate(&p, 1),
            Ok(Evaluation::value(expected(1.5, 3, "relu", 1)))
        );
        let e = obj.evaluate(&params(-2.0, 3, "relu"), 1);
        assert_eq!(
            failure(&e),
            "program reported an error: ValueError: x must be >= 0"
        );
        let e = obj.evaluate(&p, 5);
        assert_eq!(
            failure(&e),
            "program reported an error: the objective returned nan"
        );
        let e = obj.evaluate(&p, 6).unwrap();
        assert_eq!(e.y, expected(1.5, 3, "relu", 6));
        assert!(e.info.unwrap()["draw"].is_f64());
        // Info that JSON cannot hold as it is gets converted, not the evaluation lost.
        let info = obj.evaluate(&p, 8).unwrap().info.unwrap();
        assert_eq!(info["nan"], serde_json::Value::Null);
        assert_eq!(info["pair"], serde_json::json!([1, 2]));
        assert!(info["odd"].as_str().unwrap().starts_with("<object object"));
        assert_eq!(info["3"], "int key");
        // All of that from one process: errors do not cost a restart.
        assert_eq!(obj.processes_started(), 1);
    }
}

#[test]
fn python_helper_seeds_random_per_request() {
    let objs = helper_objectives();
    let p = params(0.0, 0, "");
    let draws: Vec<f64> = objs
        .iter()
        .flat_map(|o| [o.evaluate(&p, 7).unwrap().y, o.evaluate(&p, 7).unwrap().y])
        .collect();
    // The same seed gives the same draw in a reused worker and in another process.
    assert!(draws.iter().all(|&d| d == draws[0]), "{draws:?}");
    let other = objs[0].evaluate(&p, 17).unwrap().y;
    assert_ne!(other, draws[0]);
}

#[test]
fn python_helper_in_per_eval_mode() {
    let obj = CommandObjective::new(
        &spec(
            &["python3", "helper_fn.py"],
            CommandMode::PerEval,
            Some(30.0),
        ),
        &ctx(1),
    )
    .unwrap();
    let r = three(&obj);
    for (i, r) in r.iter().enumerate() {
        assert_ok(r, i as u64 + 1);
    }
    assert_eq!(obj.processes_started(), 3);
}

/// The runnable example of examples/python/ answers through the helper.
#[test]
fn python_example_objective_runs() {
    let c = Context {
        spec_dir: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/python"),
        ..ctx(1)
    };
    let obj = CommandObjective::new(
        &spec(
            &["python3", "quadratic.py"],
            CommandMode::Worker,
            Some(30.0),
        ),
        &c,
    )
    .unwrap();
    let mut p = Params::new();
    p.insert("width".into(), Value::Int(48));
    p.insert("lr".into(), Value::Num(10f64.powf(-2.5)));
    p.insert("activation".into(), Value::Str("swish".into()));
    p.insert("epochs".into(), Value::Int(20));
    let a = obj.evaluate(&p, 1).unwrap();
    let b = obj.evaluate(&p, 2).unwrap();
    assert_eq!(obj.evaluate(&p, 1).unwrap(), a, "same seed, same value");
    assert_ne!(a.y, b.y, "the seed drives the noise");
    // At the optimum of the deterministic part only the factor offset and the noise remain.
    assert!((a.y - 0.5).abs() < 0.2, "{}", a.y);
    p.insert("activation".into(), Value::Str("tanh".into()));
    let e = obj.evaluate(&p, 1);
    assert!(failure(&e).contains("unknown activation"), "{e:?}");
}

/// The band of x1 in which tests/fixtures/workers/by_region.py misbehaves, and the reason that
/// must be journalled for it.
fn band_reason(x1: f64) -> Option<&'static str> {
    match ((x1 + 1.0) * 5.0).floor() as i64 {
        1 => Some("program crashed (exit status 1) before replying; last stderr lines: "),
        3 => Some("garbage on stdout (not a JSON line): \"loss=0.25 (not a reply)\""),
        5 => Some("y is NaN; a finite number was expected"),
        7 => Some("program reported an error: band 7 refuses"),
        8 => Some("program exited early (exit status 0) without replying"),
        9 => Some("reply to the wrong id"),
        _ => None,
    }
}

/// A whole tuning run through the engine (design, Kriging, infill, replicates) against a
/// program that crashes, garbles, returns NaN, refuses, exits and answers the wrong id in
/// parts of the space: the run spends its budget, the journal holds every evaluation with its
/// reason or value, and `--jobs 1` and `--jobs 3` write the same journal.
#[test]
fn tuning_run_survives_every_fault_and_jobs_do_not_matter() {
    use spotlang::engine::{self, Options, Termination};
    let mut plan = engine::box_plan(command::NAME, &[-1.0, -1.0], &[1.0, 1.0], 30);
    plan.experiment.command = Some(spec(
        &["python3", "by_region.py"],
        CommandMode::Worker,
        Some(30.0),
    ));
    plan.control.noise = true;
    plan.control.replicates = 2;
    plan.control.design.size = 10;
    plan.control.model.budget_per_parameter = 40;
    plan.control.optimizer.fun_evals = 300;
    engine::refresh_budget(&mut plan);
    let run = |jobs: usize| {
        let dir = tempfile::tempdir().unwrap();
        engine::run_dir::prepare(dir.path(), &plan, None).expect("fresh run folder");
        let c = Context {
            log_dir: Some(dir.path().join("logs")),
            ..ctx(jobs)
        };
        let obj = spotlang::objective::build(&plan, &c).expect("python3 is there");
        let opts = Options {
            jobs,
            ..Options::default()
        };
        let out = engine::tune(&plan, dir.path(), obj.as_ref(), opts).expect("the run completes");
        assert_eq!(out.termination, Some(Termination::Budget));
        drop(obj);
        let logs = std::fs::read_dir(dir.path().join("logs")).unwrap().count();
        assert!(
            (1..=jobs).contains(&logs),
            "{logs} log files for {jobs} jobs"
        );
        let mut recs: Vec<Record> = journal::read(&dir.path().join("journal.jsonl"))
            .unwrap()
            .into_iter()
            .filter(|r| r.phase == Phase::Tune)
            .collect();
        for r in &mut recs {
            r.seconds = 0.0;
        }
        recs
    };
    let one = run(1);
    assert_eq!(one.len(), 30);
    let mut kinds = std::collections::BTreeSet::new();
    for r in &one {
        let x1 = r.params["x1"].as_f64().unwrap();
        let x2 = r.params["x2"].as_f64().unwrap();
        match band_reason(x1) {
            Some(want) => {
                assert_eq!(r.status, Status::Failed, "x1 = {x1}");
                assert_eq!(r.y, None);
                let got = r.error.as_deref().unwrap_or("");
                assert!(got.starts_with(want), "x1 = {x1}: {got}");
                kinds.insert(want);
            }
            None => {
                assert_eq!(r.status, Status::Ok, "x1 = {x1}: {:?}", r.error);
                let y = (x1 - 0.3) * (x1 - 0.3) + (x2 + 0.2) * (x2 + 0.2) + r.seed as f64 / 1000.0;
                assert_eq!(r.y, Some(y));
            }
        }
    }
    assert!(kinds.len() >= 3, "the design met too few faults: {kinds:?}");
    assert!(one.iter().filter(|r| r.status == Status::Ok).count() >= 10);
    assert_eq!(run(3), one);
}

/// A worker that has exited between requests is replaced before it is sent one, so its
/// death costs no evaluation.
#[cfg(target_os = "linux")]
#[test]
fn a_worker_gone_while_idle_is_replaced_without_a_failure() {
    let dir = tempfile::tempdir().unwrap();
    let c = Context {
        log_dir: Some(dir.path().to_path_buf()),
        ..ctx(1)
    };
    let obj = CommandObjective::new(
        &spec(&["python3", "one_shot.py"], CommandMode::Worker, Some(30.0)),
        &c,
    )
    .unwrap();
    let p = params(1.5, 3, "relu");
    for seed in 1..=3 {
        let e = assert_ok(&obj.evaluate(&p, seed), seed);
        // Wait until the one-shot program has exited before the next request.
        let pid = info_field(&e, "pid").to_string();
        let start = Instant::now();
        while alive(&pid) && start.elapsed() < Duration::from_secs(20) {
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    assert_eq!(obj.processes_started(), 3);
    let log = std::fs::read_to_string(dir.path().join("worker-1.stderr")).unwrap();
    assert_eq!(
        log.matches("while idle; a new one takes over").count(),
        2,
        "{log}"
    );
}

/// `spotlang run` on the Python example (examples/python/quadratic.toml): tuning and
/// validation succeed, stderr logs land in the run folder, and `--jobs 1` and `--jobs 3` write
/// the same journal.
#[test]
fn spotlang_run_on_the_python_example_is_independent_of_jobs() {
    let spec_file =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/python/quadratic.toml");
    let run = |jobs: &str| {
        let out = tempfile::tempdir().unwrap();
        let dir = out.path().join("run");
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_spotlang"))
            .arg("run")
            .arg(&spec_file)
            .arg("--out")
            .arg(&dir)
            .args(["--jobs", jobs])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .expect("the binary runs");
        assert!(status.success(), "spotlang run --jobs {jobs}: {status}");
        let logs = std::fs::read_dir(dir.join("logs"))
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .is_ok_and(|e| e.file_name().to_string_lossy().starts_with("worker-"))
            })
            .count();
        let mut recs = journal::read(&dir.join("journal.jsonl")).unwrap();
        for r in &mut recs {
            r.seconds = 0.0;
        }
        (recs, logs)
    };
    let (one, logs_one) = run("1");
    let (three, logs_three) = run("3");
    assert_eq!(logs_one, 1);
    assert!((1..=3).contains(&logs_three), "{logs_three}");
    let tune = one.iter().filter(|r| r.phase == Phase::Tune).count();
    assert_eq!(tune, 60);
    // The validation (5 replicates of the tuned and of the default configuration) runs on the
    // same workers.
    assert_eq!(one.len() - tune, 10);
    assert!(
        one.iter()
            .all(|r| r.status == Status::Ok && r.info.as_ref().is_some_and(|i| i["noise"].is_f64()))
    );
    assert_eq!(one, three);
}

/// A spec given by a relative path (`spotlang run specs/x.toml`) has a relative spec folder;
/// the program must still be found although the child changes into that folder first.
#[test]
fn relative_spec_folder_and_program_path() {
    let c = Context {
        spec_dir: PathBuf::from("tests/fixtures/workers"),
        ..ctx(1)
    };
    let obj = CommandObjective::new(&spec(&["./good.sh"], CommandMode::Worker, Some(30.0)), &c)
        .expect("the script exists and is executable");
    assert!(obj.program().is_absolute(), "{}", obj.program().display());
    assert_ok(&obj.evaluate(&params(1.5, 3, "relu"), 2), 2);
}

/// A spec whose program is missing stops `spotlang run` with the reason, before anything is
/// evaluated.
#[test]
fn spotlang_run_refuses_a_missing_program() {
    let dir = tempfile::tempdir().unwrap();
    let src = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/python/quadratic.toml"),
    )
    .unwrap();
    let spec_file = dir.path().join("missing.toml");
    std::fs::write(
        &spec_file,
        src.replace(r#"["python3", "quadratic.py"]"#, r#"["./train.sh"]"#),
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_spotlang"))
        .arg("run")
        .arg(&spec_file)
        .arg("--out")
        .arg(dir.path().join("run"))
        .output()
        .expect("the binary runs");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("the command cannot start: `./train.sh` does not exist"),
        "{stderr}"
    );
    assert!(
        !dir.path().join("run").exists(),
        "refused before the run folder is made"
    );
}

/// Workers sit in their own process group, so Ctrl-C does not reach them; the Python helper
/// must notice that its parent is gone and exit, even in the middle of a long evaluation.
#[cfg(target_os = "linux")]
#[test]
fn python_helper_exits_when_spotlang_dies_mid_evaluation() {
    let start = Instant::now();
    let out = std::process::Command::new(python())
        .arg(fixtures().join("orphan_parent.py"))
        .output()
        .expect("python3 runs");
    let pid = String::from_utf8_lossy(&out.stdout).trim().to_string();
    assert!(pid.parse::<u32>().is_ok(), "no pid: {out:?}");
    while alive(&pid) && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(!alive(&pid), "orphaned worker {pid} still running");
    // It went because of the watcher (about a second), not because its evaluation ended.
    assert!(start.elapsed() < Duration::from_secs(10));
}

/// The example exists in both spec forms, and they compile to the same plan, whose command
/// is what the example's objective needs.
#[test]
fn python_example_specs_agree() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/python");
    let load = |f: &str| match spotlang::frontend::load(&dir.join(f)) {
        Ok(l) => l.plan,
        Err(e) => panic!("{f}: {}", e.rendered),
    };
    let toml = load("quadratic.toml");
    assert_eq!(load("quadratic.spot"), toml);
    let c = toml.experiment.command.expect("a command objective");
    assert_eq!(c.argv, ["python3", "quadratic.py"]);
    assert_eq!((c.mode, c.timeout), (CommandMode::Worker, Some(60.0)));
}

/// A line printed after a reply would be read as the next reply; the worker is replaced
/// before the next request instead, so the stray line costs no evaluation.
#[test]
fn output_after_a_reply_costs_no_evaluation() {
    let dir = tempfile::tempdir().unwrap();
    let c = Context {
        log_dir: Some(dir.path().to_path_buf()),
        ..ctx(1)
    };
    let obj = CommandObjective::new(
        &spec(&["python3", "chatty.py"], CommandMode::Worker, Some(30.0)),
        &c,
    )
    .unwrap();
    let p = params(1.5, 3, "relu");
    assert_ok(&obj.evaluate(&p, 1), 1);
    assert_ok(&obj.evaluate(&p, 2), 2);
    // The stray line travels with the reply; give the reader thread a moment to pass it on.
    std::thread::sleep(Duration::from_millis(200));
    assert_ok(&obj.evaluate(&p, 3), 3);
    assert_eq!(obj.processes_started(), 2);
    let log = std::fs::read_to_string(dir.path().join("worker-1.stderr")).unwrap();
    assert!(
        log.contains("printed \"evaluation done.\" after its reply; a new one takes over"),
        "{log}"
    );
}

/// Per-eval: a program that replies and then lingers keeps its reply and is killed after a
/// short grace, so it neither blocks the run nor stays behind.
#[cfg(target_os = "linux")]
#[test]
fn per_eval_program_that_lingers_after_replying_is_killed_and_its_reply_kept() {
    let dir = tempfile::tempdir().unwrap();
    let pid_file = dir.path().join("pid");
    let mut s = spec(&["python3", "linger.py"], CommandMode::PerEval, Some(30.0));
    s.env
        .insert("LINGER_PID_FILE".into(), pid_file.display().to_string());
    let obj = CommandObjective::new(&s, &ctx(1)).unwrap();
    let start = Instant::now();
    assert_ok(&obj.evaluate(&params(1.5, 3, "relu"), 4), 4);
    assert!(
        start.elapsed() < Duration::from_secs(15),
        "{:?}",
        start.elapsed()
    );
    let pid = wait_for_file(&pid_file);
    assert!(!alive(pid.trim()), "lingering program {pid} still running");
}
