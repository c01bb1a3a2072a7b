//! The executor against a real Slurm (scripts/local-slurm.sh starts a one-machine cluster;
//! `.ci/run` does so before the tests). Without a reachable Slurm these tests print a note and
//! pass, except under `CI=true`, where a missing Slurm is a failure.
//!
//! Every Slurm run is compared with the local run of the same spec: the journals, sorted by
//! phase and evaluation and without timing fields, must be equal. The local tests of
//! `spotlang worker` and of retries after a lost worker run everywhere.

use spotlang::journal::{self, Record};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Slurm tests one at a time: they count jobs in the queue, and 2 cores run them.
static SLURM: Mutex<()> = Mutex::new(());

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_spotlang")
}

fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/workers")
}

/// Whether `srun` can start a step; under `CI=true` its absence fails the test.
fn slurm() -> Option<std::sync::MutexGuard<'static, ()>> {
    static REACHABLE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let guard = SLURM
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let ok = *REACHABLE.get_or_init(|| {
        Command::new("timeout")
            .args(["30", "srun", "--quiet", "-n1", "-t", "1", "true"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    });
    if ok {
        return Some(guard);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("CI=true but no Slurm is reachable (`srun` fails): start scripts/local-slurm.sh");
    }
    eprintln!("note: skipped, no Slurm reachable (start one with scripts/local-slurm.sh start)");
    None
}

/// The journal sorted by phase and evaluation, timing fields zeroed.
fn journal_of(dir: &Path) -> Vec<Record> {
    let mut v = journal::read(&dir.join("journal.jsonl")).expect("the journal reads");
    for r in &mut v {
        r.seconds = 0.0;
    }
    v.sort_by_key(|r| (format!("{:?}", r.phase), r.eval));
    v
}

use crate::support::python;

/// A small experiment on the fixture worker plain.py (x numeric, n integer, act factor), with
/// `extra` lines added to `[objective]` and `[control]`.
fn command_spec(dir: &Path, objective_extra: &str, control_extra: &str) -> PathBuf {
    let script = fixtures().join("plain.py");
    let spec = dir.join("plain.toml");
    std::fs::write(
        &spec,
        format!(
            "[experiment]\nname = \"plain\"\nobjective = \"command\"\n\n\
             [objective]\ncommand = [{:?}, {:?}]\n{objective_extra}\n\n\
             [tunevars.x]\ntype = \"numeric\"\nlower = 0\nupper = 3\n\n\
             [tunevars.n]\ntype = \"integer\"\nlower = 1\nupper = 5\n\n\
             [tunevars.act]\ntype = \"factor\"\nlevels = [\"relu\", \"swish\", \"tanh\"]\n\n\
             [control]\nfun_evals = 12\nnoise = true\nseed_fun = 1\n\
             design = {{ type = \"lhd\", size = 8 }}\n{control_extra}\n",
            python(),
            script.display().to_string()
        ),
    )
    .unwrap();
    spec
}

fn builtin_spec(dir: &Path, control_extra: &str) -> PathBuf {
    let spec = dir.join("branin.toml");
    std::fs::write(
        &spec,
        format!(
            "[experiment]\nname = \"branin\"\nobjective = \"branin\"\n\n\
             [tunevars.x1]\ntype = \"numeric\"\nlower = -5\nupper = 10\n\n\
             [tunevars.x2]\ntype = \"numeric\"\nlower = 0\nupper = 15\n\n\
             [control]\nfun_evals = 12\nseed_spot = 2\n\
             design = {{ type = \"lhd\", size = 8 }}\n{control_extra}\n"
        ),
    )
    .unwrap();
    spec
}

/// `spotlang run SPEC --out DIR ARGS…`, from a folder that is not the repository.
fn run(spec: &Path, dir: &Path, args: &[&str]) -> Output {
    let out = Command::new(bin())
        .arg("run")
        .arg(spec)
        .arg("--out")
        .arg(dir)
        .arg("--quiet")
        .args(args)
        .current_dir(spec.parent().unwrap())
        .output()
        .expect("spotlang starts");
    assert!(
        out.status.success(),
        "spotlang run {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn attempts(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("logs/attempts.jsonl"))
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).expect("attempt lines are JSON"))
        .collect()
}

/// Jobs of ours in the queue (by job name).
fn queued(name: &str) -> usize {
    Command::new("squeue")
        .args(["-h", "-n", name, "-o", "%i"])
        .output()
        .map_or(0, |o| String::from_utf8_lossy(&o.stdout).lines().count())
}

fn wait_for(what: &str, limit: Duration, mut done: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !done() {
        assert!(t0.elapsed() < limit, "waited {limit:?} for {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn lines(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("journal.jsonl")).map_or(0, |t| t.lines().count())
}

// ---- local: `spotlang worker` and lost-worker retries ----

/// The executor is in the plan (so `plan.json` says how a run was executed) but not in its
/// fingerprint: a run started locally resumes under Slurm and the other way round.
#[test]
fn the_executor_is_not_part_of_the_fingerprint() {
    use spotlang::engine::{box_plan, run_dir};
    use spotlang::executor::ExecutorKind;
    let mut p = box_plan("sphere", &[0.0], &[1.0], 10);
    let local = run_dir::fingerprint(&p);
    assert!(!serde_json::to_string(&p).unwrap().contains("executor"));
    p.control.executor.kind = ExecutorKind::Slurm;
    p.control.executor.partition = Some("gpu".into());
    p.control.executor.retries = 5;
    assert!(serde_json::to_string(&p).unwrap().contains("\"executor\""));
    assert_eq!(run_dir::fingerprint(&p), local);
    p.control.fun_evals += 1;
    assert_ne!(run_dir::fingerprint(&p), local);
}

/// A built-in served by `spotlang worker` as a command objective gives the in-process run's
/// journal, values bit for bit.
#[test]
fn spotlang_worker_serves_a_builtin_like_the_in_process_objective() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = builtin_spec(tmp.path(), "");
    let local = tmp.path().join("local");
    run(&spec, &local, &[]);
    let worker_spec = tmp.path().join("worker.toml");
    let text = std::fs::read_to_string(&spec).unwrap().replace(
        "objective = \"branin\"\n",
        &format!(
            "objective = \"command\"\n\n[objective]\ncommand = [{:?}, \"worker\", \"branin\"]\n",
            bin()
        ),
    );
    std::fs::write(&worker_spec, text).unwrap();
    let served = tmp.path().join("served");
    run(&worker_spec, &served, &["--jobs", "2"]);
    let (a, b) = (journal_of(&local), journal_of(&served));
    assert_eq!(a.len(), 12);
    assert_eq!(a, b);
}

/// `spotlang worker` answers requests on stdin, including an error for bad parameters.
#[test]
fn spotlang_worker_speaks_the_protocol() {
    use std::io::Write;
    let mut child = Command::new(bin())
        .args(["worker", "sphere"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    writeln!(
        stdin,
        r#"{{"id": 4, "params": {{"x1": 1.5, "x2": -2.0}}, "seed": 1}}"#
    )
    .unwrap();
    writeln!(stdin, r#"{{"id": 5, "params": {{"x1": "a"}}, "seed": 1}}"#).unwrap();
    drop(stdin);
    let out = child.wait_with_output().unwrap();
    let replies: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(replies.len(), 2);
    assert_eq!(replies[0]["id"], 4);
    assert_eq!(replies[0]["y"], 1.5 * 1.5 + 4.0);
    assert_eq!(replies[1]["id"], 5);
    assert!(replies[1]["error"].is_string(), "{}", replies[1]);
    let bad = Command::new(bin())
        .args(["worker", "no-such"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
}

/// A worker killed from outside (SIGKILL) mid-evaluation is lost, not failed: its
/// evaluation runs again, the attempt goes to logs/attempts.jsonl, and the journal is the
/// journal of a run where nothing happened. With `retries = 0` the same kill is a failure.
#[test]
fn a_lost_local_worker_is_retried_and_the_journal_is_unchanged() {
    let tmp = tempfile::tempdir().unwrap();
    let clean = tmp.path().join("clean");
    run(&command_spec(tmp.path(), "", ""), &clean, &[]);
    let marker = tmp.path().join("died");
    let env = format!(
        "env = {{ SPOTLANG_TEST_AT = \"3\", SPOTLANG_TEST_DO = \"die\", SPOTLANG_TEST_ONCE = {:?} }}",
        marker.display().to_string()
    );
    let spec = command_spec(tmp.path(), &env, "");
    let lost = tmp.path().join("lost");
    run(&spec, &lost, &[]);
    assert!(marker.exists(), "the fixture never killed itself");
    assert_eq!(journal_of(&lost), journal_of(&clean));
    let a = attempts(&lost);
    assert_eq!(a.len(), 1, "{a:?}");
    assert_eq!(a[0]["attempt"], 1);
    assert_eq!(a[0]["then"], "retried");
    assert_eq!(a[0]["lost"], "killed by signal 9");

    std::fs::remove_file(&marker).unwrap();
    let spec = command_spec(tmp.path(), &env, "executor = { retries = 0 }");
    let failed = tmp.path().join("failed");
    run(&spec, &failed, &[]);
    let j = journal_of(&failed);
    let bad: Vec<&Record> = j.iter().filter(|r| r.y.is_none()).collect();
    assert_eq!(bad.len(), 1);
    let why = bad[0].error.as_deref().unwrap_or("");
    assert!(
        why.starts_with("program crashed (killed by signal 9, SIGKILL)"),
        "{why}"
    );
    assert_eq!(attempts(&failed)[0]["then"], "failed");
}

/// `spotlang sbatch` prints a script that asks for the workers and runs the driver.
#[test]
fn sbatch_prints_a_ready_script() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = builtin_spec(
        tmp.path(),
        "executor = { type = \"slurm\", partition = \"short\", cpus_per_task = 2, mem = \"4G\" }",
    );
    let out = Command::new(bin())
        .args(["sbatch"])
        .arg(&spec)
        .args(["--workers", "8", "--time", "2:00:00", "--out", "runs/b"])
        .current_dir(tmp.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = String::from_utf8(out.stdout).unwrap();
    assert!(s.starts_with("#!/bin/bash\n"), "{s}");
    for want in [
        "#SBATCH --ntasks=8\n",
        "#SBATCH --cpus-per-task=2\n",
        "#SBATCH --partition=short\n",
        "#SBATCH --mem-per-cpu=2048M\n",
        "#SBATCH --time=2:00:00\n",
        " --executor slurm --jobs 8\n",
    ] {
        assert!(s.contains(want), "{want:?} missing from\n{s}");
    }
    let bad = Command::new(bin())
        .args(["sbatch"])
        .arg(&spec)
        .args(["--time", "2h"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
}

// ---- against Slurm ----

/// A built-in objective through `srun` workers gives the local journal, for 1, 2 and 4.
#[test]
fn slurm_builtin_objective_gives_the_local_journal() {
    let Some(_slurm) = slurm() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let spec = builtin_spec(tmp.path(), "");
    let local = tmp.path().join("local");
    run(&spec, &local, &[]);
    let want = journal_of(&local);
    for jobs in ["1", "2", "4"] {
        let dir = tmp.path().join(format!("slurm-{jobs}"));
        run(&spec, &dir, &["--executor", "slurm", "--jobs", jobs]);
        assert_eq!(journal_of(&dir), want, "{jobs} workers");
        assert!(dir.join("logs/worker-1.stderr").exists());
    }
}

/// A Python command objective through `srun` workers gives the local journal, 1, 2 and 4.
#[test]
fn slurm_python_objective_gives_the_local_journal() {
    let Some(_slurm) = slurm() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let spec = command_spec(tmp.path(), "", "");
    let local = tmp.path().join("local");
    run(&spec, &local, &[]);
    let want = journal_of(&local);
    assert_eq!(want.len(), 12);
    let spec = command_spec(
        tmp.path(),
        "",
        "executor = { type = \"slurm\", retries = 1 }",
    );
    for jobs in ["1", "2", "4"] {
        let dir = tmp.path().join(format!("slurm-{jobs}"));
        run(&spec, &dir, &["--jobs", jobs]);
        assert_eq!(journal_of(&dir), want, "{jobs} workers");
        assert!(attempts(&dir).is_empty());
    }
}

/// `scancel` of a worker step in the middle of an evaluation: the evaluation is re-run on a
/// new worker, the attempt is logged, and the journal is the local run's.
#[test]
fn slurm_cancelled_worker_is_retried() {
    let Some(_slurm) = slurm() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let local = tmp.path().join("local");
    run(&command_spec(tmp.path(), "", ""), &local, &[]);
    let spec = command_spec(
        tmp.path(),
        &format!(
            "env = {{ SPOTLANG_TEST_AT = \"3\", SPOTLANG_TEST_DO = \"pause:4\", SPOTLANG_TEST_ONCE = {:?} }}",
            tmp.path().join("paused").display().to_string()
        ),
        "executor = { type = \"slurm\", srun_args = [\"--job-name=spotlang-cancel\"] }",
    );
    let dir = tmp.path().join("slurm");
    let child = Command::new(bin())
        .arg("run")
        .arg(&spec)
        .arg("--out")
        .arg(&dir)
        .arg("--quiet")
        .current_dir(tmp.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Two replies in, the worker is asleep in its third request.
    wait_for("two evaluations", Duration::from_secs(60), || {
        lines(&dir) >= 2
    });
    std::thread::sleep(Duration::from_millis(500));
    assert_eq!(lines(&dir), 2);
    let st = Command::new("scancel")
        .args(["--name", "spotlang-cancel"])
        .status()
        .unwrap();
    assert!(st.success());
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(journal_of(&dir), journal_of(&local));
    let a = attempts(&dir);
    assert_eq!(a.len(), 1, "{a:?}");
    assert_eq!(a[0]["lost"], "cancelled by Slurm", "{a:?}");
    assert_eq!(a[0]["then"], "retried");
    wait_for(
        "the workers to leave the queue",
        Duration::from_secs(20),
        || queued("spotlang-cancel") == 0,
    );
}

/// A worker over the spec's own `timeout` is a timeout failure with its reason, as locally,
/// is not retried, and its step is gone from the queue.
#[test]
fn slurm_worker_over_its_timeout_is_a_timeout_failure() {
    let Some(_slurm) = slurm() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let objective = |marker: &str| {
        format!(
            "timeout = 2\nenv = {{ SPOTLANG_TEST_AT = \"2\", SPOTLANG_TEST_DO = \"pause:60\", SPOTLANG_TEST_ONCE = {:?} }}",
            tmp.path().join(marker).display().to_string()
        )
    };
    let local = tmp.path().join("local");
    run(
        &command_spec(tmp.path(), &objective("local-once"), ""),
        &local,
        &[],
    );
    let want = journal_of(&local);
    let timed_out: Vec<&Record> = want.iter().filter(|r| r.y.is_none()).collect();
    assert_eq!(timed_out.len(), 1);
    assert!(
        timed_out
            .iter()
            .all(|r| r.error.as_deref() == Some("timed out after 2 s")),
        "{timed_out:?}"
    );
    let spec = command_spec(
        tmp.path(),
        &objective("slurm-once"),
        "executor = { type = \"slurm\", srun_args = [\"--job-name=spotlang-timeout\"] }",
    );
    // One worker: which evaluation is a process's second request depends on scheduling.
    let dir = tmp.path().join("slurm");
    run(&spec, &dir, &[]);
    assert_eq!(journal_of(&dir), want);
    assert!(attempts(&dir).is_empty());
    wait_for(
        "the timed-out steps to leave the queue",
        Duration::from_secs(20),
        || queued("spotlang-timeout") == 0,
    );
}

/// A worker still busy when the executor's `time` (Slurm's smallest, 1 minute) runs out is
/// lost to the time limit; with `retries = 0` its evaluation is failed with that reason, the
/// attempt is logged, and no job is left in the queue.
#[test]
fn slurm_worker_past_its_slurm_time_limit_fails_with_its_reason() {
    let Some(_slurm) = slurm() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let spec = tmp.path().join("sphere.toml");
    std::fs::write(
        &spec,
        format!(
            "[experiment]\nname = \"sphere\"\nobjective = \"command\"\n\n\
             [objective]\ncommand = [{:?}, {:?}]\nenv = {{ SPHERE_SLEEP = \"300\" }}\n\n\
             [tunevars.x]\ntype = \"numeric\"\nlower = -1\nupper = 1\n\n\
             [control]\nfun_evals = 1\ndesign = {{ type = \"lhd\", size = 1 }}\n\
             executor = {{ type = \"slurm\", time = \"1\", retries = 0, \
             srun_args = [\"--job-name=spotlang-timelimit\"] }}\n",
            python(),
            fixtures().join("sphere.py").display().to_string()
        ),
    )
    .unwrap();
    let dir = tmp.path().join("slurm");
    let t0 = Instant::now();
    run(&spec, &dir, &[]);
    let j = journal_of(&dir);
    assert_eq!(j.len(), 1, "{j:?}");
    assert!(j[0].y.is_none(), "{j:?}");
    let why = j[0].error.as_deref().unwrap_or("");
    assert!(
        why.ends_with("(worker lost: past its Slurm time limit)"),
        "{why}"
    );
    assert!(why.contains("DUE TO TIME LIMIT"), "{why}");
    let a = attempts(&dir);
    assert_eq!(a.len(), 1, "{a:?}");
    assert_eq!(a[0]["attempt"], 1);
    assert_eq!(a[0]["lost"], "past its Slurm time limit", "{a:?}");
    assert_eq!(a[0]["then"], "failed");
    assert!(why.starts_with(a[0]["reason"].as_str().unwrap()), "{a:?}");
    // Limit 1 minute, checked by Slurm about every 30 s, then KillWait (2 s locally).
    assert!(
        t0.elapsed() < Duration::from_secs(150),
        "{:?}",
        t0.elapsed()
    );
    wait_for(
        "the timed-out job to leave the queue",
        Duration::from_secs(20),
        || queued("spotlang-timelimit") == 0,
    );
}

/// The driver killed with SIGKILL mid-run leaves no job behind, and the rerun resumes to the
/// local run's journal.
#[test]
fn slurm_driver_killed_resumes_and_leaves_no_job() {
    let Some(_slurm) = slurm() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let local = tmp.path().join("local");
    run(&command_spec(tmp.path(), "", ""), &local, &[]);
    let spec = command_spec(
        tmp.path(),
        "env = { SPOTLANG_TEST_SLEEP = \"0.3\" }",
        "executor = { type = \"slurm\", srun_args = [\"--job-name=spotlang-driver\"] }",
    );
    let dir = tmp.path().join("slurm");
    let mut child = Command::new(bin())
        .arg("run")
        .arg(&spec)
        .arg("--out")
        .arg(&dir)
        .args(["--quiet", "--jobs", "2"])
        .current_dir(tmp.path())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for("three evaluations", Duration::from_secs(60), || {
        lines(&dir) >= 3
    });
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(lines(&dir) < 12, "the run finished before the kill");
    wait_for(
        "the orphaned workers to leave the queue",
        Duration::from_secs(30),
        || queued("spotlang-driver") == 0,
    );
    run(&spec, &dir, &["--jobs", "2"]);
    assert_eq!(journal_of(&dir), journal_of(&local));
    // A finished job may stay listed for a moment while Slurm completes it.
    wait_for(
        "the workers to leave the queue",
        Duration::from_secs(20),
        || queued("spotlang-driver") == 0,
    );
}

/// The script `spotlang sbatch` prints, submitted with `sbatch --wait`, runs the experiment in
/// one allocation (driver in the batch step, workers as its job steps) to the local journal.
#[test]
fn slurm_sbatch_script_runs_to_the_local_journal() {
    let Some(_slurm) = slurm() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let spec = builtin_spec(tmp.path(), "");
    let local = tmp.path().join("local");
    run(&spec, &local, &[]);
    let out = Command::new(bin())
        .arg("sbatch")
        .arg(&spec)
        .args(["--workers", "2", "--time", "10", "--out", "runs/batch"])
        .current_dir(tmp.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let script = tmp.path().join("run.sbatch");
    std::fs::write(&script, &out.stdout).unwrap();
    let st = Command::new("timeout")
        .args(["120", "sbatch", "--wait", "--quiet"])
        .arg(&script)
        .current_dir(tmp.path())
        .status()
        .unwrap();
    assert!(st.success(), "sbatch --wait: {st}");
    let dir = tmp.path().join("runs/batch");
    assert_eq!(journal_of(&dir), journal_of(&local));
    assert!(dir.join("report.html").exists());
}
