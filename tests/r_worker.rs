//! The R helper (examples/r/spotlang_worker.R) and the R example (examples/r/) against a real
//! `Rscript`: the example through `spotlang run` with one and two jobs, the helper's
//! guarantees (stdout shielded, seeds, types, errors and warnings as replies, crashes, exit
//! with spotlang) and the R snippet that reads a run folder.
//!
//! Without `Rscript` (or without its `jsonlite` and `rpart` packages) these tests print a note
//! and pass; with `CI=true` they fail instead, since `.ci/run` installs R.

use indexmap::IndexMap;
use spotlang::journal::{self, Phase, Record, Status};
use spotlang::objective::command::CommandObjective;
use spotlang::objective::{Context, EvalError, Evaluation, Objective};
use spotlang::plan::{CommandMode, CommandSpec};
use spotlang::value::Value;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fixtures() -> PathBuf {
    repo().join("tests/fixtures/workers")
}

/// The absolute path of a working `Rscript` with jsonlite and rpart, or `None`.
fn rscript_found() -> Option<&'static str> {
    static RSCRIPT: std::sync::OnceLock<Option<String>> = std::sync::OnceLock::new();
    RSCRIPT
        .get_or_init(|| {
            let probe = "for (p in c('jsonlite', 'rpart')) \
                         if (!requireNamespace(p, quietly = TRUE)) quit(status = 3); \
                         cat(file.path(R.home('bin'), 'Rscript'))";
            let out = Command::new("Rscript")
                .args(["-e", probe])
                .stdin(Stdio::null())
                .output()
                .ok()?;
            let path = String::from_utf8(out.stdout).ok()?;
            (out.status.success() && Path::new(path.trim()).exists())
                .then(|| path.trim().to_string())
        })
        .as_deref()
}

/// `Rscript`, or a note and `None` (the test then passes without running); under `CI=true` a
/// missing R fails the test.
fn rscript(test: &str) -> Option<&'static str> {
    let found = rscript_found();
    if found.is_none() {
        assert_ne!(
            std::env::var("CI").as_deref(),
            Ok("true"),
            "{test}: CI=true but no Rscript with jsonlite and rpart (.ci/run installs them)"
        );
        eprintln!("note: {test} skipped: no Rscript with the jsonlite and rpart packages");
    }
    found
}

fn spec(argv: &[&str], mode: CommandMode, env: &[(&str, &str)]) -> CommandSpec {
    CommandSpec {
        argv: argv.iter().map(std::string::ToString::to_string).collect(),
        mode,
        timeout: Some(60.0),
        env: env
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect::<IndexMap<_, _>>(),
        cwd: None,
    }
}

fn objective(argv: &[&str], mode: CommandMode, env: &[(&str, &str)]) -> CommandObjective {
    let ctx = Context {
        spec_dir: fixtures(),
        log_dir: None,
        jobs: 1,
    };
    CommandObjective::new(&spec(argv, mode, env), &ctx).expect("Rscript and the fixtures exist")
}

use crate::support::params;

/// What tests/fixtures/workers/r_helper_fn.R computes, in the same order of operations.
fn expected(x: f64, n: i64, act: &str, seed: u64) -> f64 {
    x * x + n as f64 + act.len() as f64 + seed as f64 / 1000.0
}

fn failure(r: &Result<Evaluation, EvalError>) -> String {
    match r {
        Err(e) => e.to_string(),
        Ok(e) => panic!("expected a failure, got {e:?}"),
    }
}

/// `spotlang run SPEC --out DIR --jobs N`, started from a folder other than the repository.
fn spotlang_run(spec: &Path, dir: &Path, jobs: &str) {
    let cwd = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_spotlang"))
        .current_dir(cwd.path())
        .arg("run")
        .arg(spec)
        .arg("--out")
        .arg(dir)
        .args(["--jobs", jobs])
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "spotlang run {} --jobs {jobs}: {}\n{}",
        spec.display(),
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The journal without its timing field, which is the only part that may differ between runs.
fn journal_without_timing(dir: &Path) -> Vec<Record> {
    let mut recs = journal::read(&dir.join("journal.jsonl")).unwrap();
    for r in &mut recs {
        r.seconds = 0.0;
    }
    recs
}

fn worker_logs(dir: &Path) -> Vec<String> {
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir.join("logs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("worker-"))
        })
        .collect();
    names.sort();
    names
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect()
}

/// The example exists in both spec forms; they compile to the same plan, and so does what
/// `spotlang fmt --to spot` makes of the TOML form.
#[test]
fn r_example_specs_agree() {
    let dir = repo().join("examples/r");
    let load = |p: &Path| match spotlang::frontend::load(p) {
        Ok(l) => l.plan,
        Err(e) => panic!("{}: {}", p.display(), e.rendered),
    };
    let toml = load(&dir.join("rpart.toml"));
    assert_eq!(load(&dir.join("rpart.spot")), toml);
    let out = Command::new(env!("CARGO_BIN_EXE_spotlang"))
        .current_dir(std::env::temp_dir())
        .arg("fmt")
        .arg(dir.join("rpart.toml"))
        .args(["--to", "spot"])
        .output()
        .expect("the binary runs");
    assert!(out.status.success(), "{out:?}");
    let tmp = tempfile::tempdir().unwrap();
    let converted = tmp.path().join("rpart.spot");
    std::fs::write(&converted, &out.stdout).unwrap();
    assert_eq!(load(&converted), toml);
    let c = toml.experiment.command.expect("a command objective");
    assert_eq!(c.argv, ["Rscript", "rpart_worker.R"]);
    assert_eq!(c.mode, CommandMode::Worker);
}

/// `spotlang run` on the R example: tuning and validation succeed with values that only a
/// cross-validated error of the 81 kyphosis cases can take, the stderr logs land in the run
/// folder, `--jobs 1` and `--jobs 2` write the same journal (not compared with fixed numbers:
/// the proposals belong to the tuner), and examples/r/read_run.R redraws the plots from it.
#[test]
fn r_example_runs_identically_with_one_and_two_jobs() {
    let Some(r) = rscript("r_example_runs_identically_with_one_and_two_jobs") else {
        return;
    };
    let spec_file = repo().join("examples/r/rpart.toml");
    let out = tempfile::tempdir().unwrap();
    let (d1, d2) = (out.path().join("jobs1"), out.path().join("jobs2"));
    spotlang_run(&spec_file, &d1, "1");
    spotlang_run(&spec_file, &d2, "2");
    let one = journal_without_timing(&d1);
    let tune = one.iter().filter(|r| r.phase == Phase::Tune).count();
    assert_eq!(tune, 40);
    assert_eq!(
        one.len() - tune,
        20,
        "10 validation replicates of tuned and default"
    );
    for rec in &one {
        assert_eq!(rec.status, Status::Ok, "{:?}", rec.error);
        let y = rec.y.unwrap();
        let wrong = y * 81.0;
        assert!(
            (0.0..=1.0).contains(&y) && (wrong - wrong.round()).abs() < 1e-9,
            "not a misclassification rate of 81 cases: {y}"
        );
        let leaves = rec.info.as_ref().and_then(|i| i["leaves"].as_f64());
        assert!(leaves.is_some_and(|l| l >= 1.0), "{:?}", rec.info);
        let folds = if rec.phase == Phase::Tune { 5 } else { 10 };
        assert_eq!(rec.params["folds"], Value::Int(folds));
    }
    assert_eq!(worker_logs(&d1).len(), 1);
    assert!((1..=2).contains(&worker_logs(&d2).len()));
    assert_eq!(journal_without_timing(&d2), one);

    // The README's snippet reads results.csv and summary.json and draws two PNGs.
    let cwd = tempfile::tempdir().unwrap();
    let snippet = Command::new(r)
        .current_dir(cwd.path())
        .arg(repo().join("examples/r/read_run.R"))
        .arg(&d1)
        .output()
        .expect("Rscript runs");
    assert!(snippet.status.success(), "{snippet:?}");
    for png in ["r-validation.png", "r-progress.png"] {
        let bytes = std::fs::read(d1.join(png)).unwrap();
        assert!(
            bytes.len() > 1000 && bytes.starts_with(b"\x89PNG"),
            "{png}: {} bytes",
            bytes.len()
        );
    }
    let printed = String::from_utf8_lossy(&snippet.stdout);
    assert!(
        printed.contains("$minsplit") && printed.contains("$p_value"),
        "{printed}"
    );
}

/// tests/fixtures/workers/r_faults.toml: one configuration, seeds 1..8, through `spotlang run`.
/// Every fault of the helper's list is journalled with its reason, the values that succeed are
/// exact, stray output lands in the log, and `--jobs 1` and `--jobs 2` agree.
#[test]
fn r_helper_faults_are_journalled_with_their_reasons() {
    if rscript("r_helper_faults_are_journalled_with_their_reasons").is_none() {
        return;
    }
    let spec_file = fixtures().join("r_faults.toml");
    let out = tempfile::tempdir().unwrap();
    let (d1, d2) = (out.path().join("jobs1"), out.path().join("jobs2"));
    spotlang_run(&spec_file, &d1, "1");
    spotlang_run(&spec_file, &d2, "2");
    let one = journal_without_timing(&d1);
    assert_eq!(one.len(), 8);
    for (i, rec) in one.iter().enumerate() {
        assert_eq!(rec.seed, i as u64 + 1);
    }
    let x = one[0].params["x"].as_f64().unwrap();
    for seed in [1, 4] {
        let rec = &one[seed - 1];
        assert_eq!(rec.status, Status::Ok, "seed {seed}: {:?}", rec.error);
        assert_eq!(rec.y, Some(expected(x, 3, "relu", seed as u64)));
    }
    let reason = |seed: usize| one[seed - 1].error.clone().unwrap_or_default();
    for seed in [2, 3, 5, 6, 7, 8] {
        assert_eq!(one[seed - 1].status, Status::Failed, "seed {seed}");
        assert_eq!(one[seed - 1].y, None);
    }
    assert_eq!(
        reason(2),
        "program reported an error: Error: refusing seed 2"
    );
    assert_eq!(
        reason(3),
        "program reported an error: Warning: seed 3 looks suspicious"
    );
    assert_eq!(
        reason(5),
        "program reported an error: the objective returned NaN"
    );
    assert!(
        reason(6).starts_with("program crashed (exit status 3) before replying; last stderr")
            && reason(6).ends_with("about to quit"),
        "{}",
        reason(6)
    );
    // A SIGKILL is a lost worker to spotlang (it cannot tell who sent it): the evaluation is
    // re-run twice (the default `executor.retries`), then journalled as failed.
    assert!(
        reason(7).starts_with("program crashed (killed by signal 9, SIGKILL) before replying")
            && reason(7).contains("retries spent"),
        "{}",
        reason(7)
    );
    // A child process writes to the real stdout, past R's sink: the documented limit.
    assert_eq!(
        reason(8),
        "garbage on stdout (not a JSON line): \"output of a child process\""
    );
    // The function's own info arrives: params typed as the spec declares them.
    let info = one[3].info.as_ref().expect("seed 4 returns info");
    assert_eq!(
        info["classes"],
        serde_json::json!({"x": "numeric", "n": "integer", "act": "character"})
    );
    let log = &worker_logs(&d1)[0];
    // Stray print/cat output went to stderr, not to the protocol; the error's calls too.
    let cat_lines = log.lines().filter(|l| *l == "stray cat output").count();
    assert_eq!(cat_lines, 8 + 2, "{log}");
    assert!(log.contains("[1] \"relu\""), "{log}");
    assert!(
        log.contains("Error: refusing seed 2\n  at f(params, seed)"),
        "{log}"
    );
    assert!(log.contains("Warning: seed 3 looks suspicious"), "{log}");
    // Errors, warnings and NaN keep the worker; the exit, the kill (three attempts) and the
    // garbage do not, and a fresh one takes each following request.
    let started = log
        .lines()
        .filter(|l| l.starts_with("== spotlang: process ") && l.ends_with(" started =="))
        .count();
    assert_eq!(started, 3 + 2, "{log}");
    assert_eq!(journal_without_timing(&d2), one);
}

/// The helper called directly: the glue file and `Rscript spotlang_worker.R FILE:FUNCTION`
/// answer alike, errors keep the worker, set.seed makes draws depend on the seed only, and
/// `warnings = "log"` lets a warning through.
#[test]
fn r_helper_serves_a_function_in_both_forms() {
    let Some(r) = rscript("r_helper_serves_a_function_in_both_forms") else {
        return;
    };
    let glue = objective(&[r, "r_helper.R"], CommandMode::Worker, &[]);
    let script = objective(
        &[
            r,
            "../../../examples/r/spotlang_worker.R",
            "r_helper_fn.R:objective",
        ],
        CommandMode::Worker,
        &[],
    );
    let p = params(1.5, 3, "relu");
    let mut draws = Vec::new();
    for obj in [&glue, &script] {
        assert_eq!(
            obj.evaluate(&p, 1),
            Ok(Evaluation::value(expected(1.5, 3, "relu", 1)))
        );
        let e = obj.evaluate(&params(-2.0, 3, "relu"), 1);
        assert_eq!(
            failure(&e),
            "program reported an error: Error: x must be >= 0"
        );
        assert_eq!(
            failure(&obj.evaluate(&p, 10)),
            "program reported an error: the objective returned character of length 1; \
             a single number was expected"
        );
        let a = obj.evaluate(&p, 11).unwrap();
        let b = obj.evaluate(&p, 12).unwrap();
        assert_eq!(b.y, expected(1.5, 3, "relu", 12));
        let again = obj.evaluate(&p, 11).unwrap();
        assert_eq!(
            again.y, a.y,
            "the same seed, the same draw in a reused worker"
        );
        draws.push(a.y);
        assert_eq!(obj.processes_started(), 1, "errors cost no restart");
    }
    assert_eq!(
        draws[0], draws[1],
        "the same seed, the same draw in another process"
    );
    assert!((0.0..1.0).contains(&draws[0]));

    let lenient = objective(
        &[r, "r_helper.R"],
        CommandMode::Worker,
        &[("R_HELPER_WARNINGS", "log")],
    );
    assert_eq!(
        lenient.evaluate(&p, 3).unwrap().y,
        expected(1.5, 3, "relu", 3)
    );
}

#[test]
fn r_helper_in_per_eval_mode() {
    let Some(r) = rscript("r_helper_in_per_eval_mode") else {
        return;
    };
    let obj = objective(&[r, "r_helper.R"], CommandMode::PerEval, &[]);
    for seed in [1, 2] {
        let got = obj.evaluate(&params(0.5, 1, "ab"), seed);
        match seed {
            1 => assert_eq!(got.unwrap().y, expected(0.5, 1, "ab", 1)),
            _ => assert_eq!(
                failure(&got),
                "program reported an error: Error: refusing seed 2"
            ),
        }
    }
    assert_eq!(obj.processes_started(), 2);
}

/// Workers sit in their own process group, so Ctrl-C does not reach them: the helper must
/// notice that spotlang (here a stand-in whose pid it is given as SPOTLANG_PID) is gone and
/// exit, even in the middle of a minute-long evaluation.
#[cfg(target_os = "linux")]
#[test]
fn r_helper_exits_when_spotlang_dies_mid_evaluation() {
    let Some(r) = rscript("r_helper_exits_when_spotlang_dies_mid_evaluation") else {
        return;
    };
    let mut stand_in = Command::new("sleep")
        .arg("120")
        .spawn()
        .expect("sleep runs");
    let mut worker = Command::new(r)
        .arg("r_helper.R")
        .current_dir(fixtures())
        .env("SPOTLANG_PID", stand_in.id().to_string())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("Rscript runs");
    let mut stdin = worker.stdin.take().unwrap();
    writeln!(
        stdin,
        r#"{{"id": 1, "params": {{"x": 1.0, "n": 1, "act": "a"}}, "seed": 9}}"#
    )
    .unwrap();
    stdin.flush().unwrap();
    // The function's stray output (on stderr) says the evaluation has begun.
    let stderr = worker.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines() {
            let Ok(line) = line else { break };
            if line.contains("stray cat output") {
                let _ = tx.send(());
            }
        }
    });
    let began = rx.recv_timeout(Duration::from_secs(60));
    stand_in.kill().unwrap();
    stand_in.wait().unwrap();
    assert!(began.is_ok(), "the evaluation never started");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = worker.try_wait().unwrap() {
            break Some(s);
        }
        if start.elapsed() > Duration::from_secs(20) {
            break None;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    if status.is_none() {
        let _ = worker.kill();
        let _ = worker.wait();
    }
    // Gone because of the watcher (a second or two), not because its evaluation ended (60 s).
    assert!(
        status.is_some(),
        "orphaned R worker still running after 20 s"
    );
    drop(stdin);
}
