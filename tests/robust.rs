//! Faults are bounded: the run folder is the user's (foreign folders refused, links not
//! followed, one writer at a time), a torn journal loses nothing complete, a misbehaving
//! worker cannot hang a run or grow its memory, spotlang's death takes its workers along,
//! output that cannot be written is no panic, and sizes that cannot run are diagnostics.
//! Run-folder and process cases use the real binary and real processes; every wait is
//! bounded, so a regression fails instead of hanging.

use indexmap::IndexMap;
use spotlang::diagnostic::{Code, render};
use spotlang::frontend::compile_str;
use spotlang::objective::command::CommandObjective;
use spotlang::objective::{Context, Objective};
use spotlang::plan::{CommandMode, CommandSpec};
use spotlang::syntax::Format;
use spotlang::value::{Params, Value};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn workers() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/workers")
}

use crate::support::python;
use crate::support::spotlang_in;

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A small, quick Branin experiment: 10 design points and 2 sequential evaluations.
const BRANIN: &str = r#"
[experiment]
name = "quick"
objective = "branin"

[tunevars.x1]
type = "numeric"
lower = -5
upper = 10

[tunevars.x2]
type = "numeric"
lower = 0
upper = 15

[control]
fun_evals = 12
design = { type = "lhd", size = 10 }
optimizer = { type = "de", fun_evals = 200 }
"#;

/// A command-objective experiment over `sphere.py` (which sleeps `sleep` s per request).
fn sphere_spec(sleep: f64, fun_evals: usize) -> String {
    format!(
        r#"
[experiment]
name = "sphere"
objective = "command"

[objective]
command = [{py:?}, {script:?}]
env = {{ SPHERE_SLEEP = "{sleep}" }}
timeout = 60

[tunevars.x]
type = "numeric"
lower = -1
upper = 1

[control]
fun_evals = {fun_evals}
design = {{ type = "lhd", size = 10 }}
optimizer = {{ type = "de", fun_evals = 200 }}
"#,
        py = python(),
        script = workers().join("sphere.py").display().to_string(),
    )
}

fn journal_lines(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("journal.jsonl"))
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(str::to_string)
        .collect()
}

fn wait_bounded(child: &mut std::process::Child, limit: Duration) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(st) = child.try_wait().expect("wait works") {
            return st;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the process did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

// ---- the run folder ------------------------------------------------------------------------

#[test]
fn a_folder_spotlang_did_not_create_is_refused_and_left_untouched() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("spec.toml"), BRANIN).unwrap();
    let project = t.path().join("project");
    std::fs::create_dir(&project).unwrap();
    std::fs::write(project.join("results.csv"), "mine\n").unwrap();
    std::fs::write(project.join("spec.toml"), "my own spec\n").unwrap();
    let before: Vec<_> = std::fs::read_dir(&project).unwrap().collect();

    let out = spotlang_in(t.path(), &["run", "spec.toml", "--out", "project", "-q"]);
    assert_ne!(out.status.code(), Some(0));
    assert!(
        stderr(&out).contains("not a spotlang run folder"),
        "{}",
        stderr(&out)
    );
    // `--out .` in a project folder is the same case.
    std::fs::copy(t.path().join("spec.toml"), project.join("exp.toml")).unwrap();
    let out = spotlang_in(&project, &["run", "exp.toml", "--out", ".", "-q"]);
    assert_ne!(out.status.code(), Some(0));
    assert!(
        stderr(&out).contains("not a spotlang run folder"),
        "{}",
        stderr(&out)
    );
    std::fs::remove_file(project.join("exp.toml")).unwrap();

    assert_eq!(
        std::fs::read_to_string(project.join("results.csv")).unwrap(),
        "mine\n"
    );
    assert_eq!(
        std::fs::read_to_string(project.join("spec.toml")).unwrap(),
        "my own spec\n"
    );
    let after: Vec<_> = std::fs::read_dir(&project).unwrap().collect();
    assert_eq!(before.len(), after.len(), "nothing was added to the folder");

    // An empty folder is fine, and so is rerunning into the run folder it became.
    let empty = t.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let out = spotlang_in(t.path(), &["run", "spec.toml", "--out", "empty", "-q"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(journal_lines(&empty).len(), 12);
    let out = spotlang_in(t.path(), &["run", "spec.toml", "--out", "empty", "-q"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(journal_lines(&empty).len(), 12);
}

#[cfg(unix)]
#[test]
fn links_planted_in_a_run_folder_are_not_written_through() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("spec.toml"), BRANIN).unwrap();
    let out = spotlang_in(t.path(), &["run", "spec.toml", "--out", "run", "-q"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let run = t.path().join("run");
    let outside = t.path().join("precious.txt");
    std::fs::write(&outside, "precious\n").unwrap();
    for name in ["results.csv", "report.html", ".summary.json.tmp"] {
        let p = run.join(name);
        let _ = std::fs::remove_file(&p);
        std::os::unix::fs::symlink(&outside, &p).unwrap();
    }
    let out = spotlang_in(t.path(), &["report", "run"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&outside).unwrap(), "precious\n");
    for name in ["results.csv", "report.html", "summary.json"] {
        let m = std::fs::symlink_metadata(run.join(name)).unwrap();
        assert!(m.file_type().is_file(), "{name} is a regular file again");
    }
    // A journal that is a link is refused, not appended through.
    std::fs::remove_file(run.join("journal.jsonl")).unwrap();
    std::os::unix::fs::symlink(&outside, run.join("journal.jsonl")).unwrap();
    let out = spotlang_in(t.path(), &["run", "spec.toml", "--out", "run", "-q"]);
    assert_ne!(out.status.code(), Some(0));
    assert_eq!(std::fs::read_to_string(&outside).unwrap(), "precious\n");
}

#[test]
fn a_second_run_into_a_busy_folder_is_refused() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("spec.toml"), sphere_spec(0.25, 12)).unwrap();
    let mut first = Command::new(env!("CARGO_BIN_EXE_spotlang"))
        .args(["run", "./spec.toml", "--out", "run", "-q"])
        .current_dir(t.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let run = t.path().join("run");
    let start = Instant::now();
    while journal_lines(&run).is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the first run never journalled"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let second = spotlang_in(t.path(), &["run", "./spec.toml", "--out", "run", "-q"]);
    assert_ne!(second.status.code(), Some(0));
    assert!(
        stderr(&second).contains("another spotlang process"),
        "{}",
        stderr(&second)
    );
    let status = wait_bounded(&mut first, Duration::from_secs(120));
    assert!(status.success());
    let lines = journal_lines(&run);
    assert_eq!(
        lines.len(),
        12,
        "one writer: every evaluation journalled once"
    );
    let mut evals: Vec<u64> = lines
        .iter()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["eval"]
                .as_u64()
                .unwrap()
        })
        .collect();
    evals.sort_unstable();
    assert_eq!(evals, (0..12).collect::<Vec<u64>>());
}

#[test]
fn a_complete_last_record_without_its_newline_survives_a_resume() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("spec.toml"), BRANIN).unwrap();
    let out = spotlang_in(t.path(), &["run", "spec.toml", "--out", "run", "-q"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let path = t.path().join("run/journal.jsonl");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, text.trim_end_matches('\n')).unwrap();
    let out = spotlang_in(t.path(), &["run", "spec.toml", "--out", "run", "-q"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
    let csv = std::fs::read_to_string(t.path().join("run/results.csv")).unwrap();
    assert_eq!(csv.lines().filter(|l| l.starts_with("tune,")).count(), 12);
}

// ---- workers ------------------------------------------------------------------------------

fn command(script: &str, timeout: Option<f64>, env: &[(&str, &str)]) -> CommandSpec {
    CommandSpec {
        argv: vec![python(), workers().join(script).display().to_string()],
        mode: CommandMode::Worker,
        timeout,
        env: env
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect::<IndexMap<_, _>>(),
        cwd: None,
    }
}

fn one_param() -> Params {
    let mut p = Params::new();
    p.insert("x".into(), Value::Num(0.5));
    p
}

#[test]
fn a_worker_printing_blank_lines_forever_is_timed_out() {
    let spec = command("babble.py", Some(2.0), &[]);
    let ctx = Context {
        spec_dir: workers(),
        log_dir: None,
        jobs: 1,
    };
    let obj = CommandObjective::new(&spec, &ctx).unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(obj.evaluate(&one_param(), 1).map(|e| e.y));
    });
    let r = rx
        .recv_timeout(Duration::from_secs(60))
        .expect("the timeout fired although blank lines kept coming");
    assert_eq!(r.unwrap_err().to_string(), "timed out after 2 s");
}

#[cfg(target_os = "linux")]
fn peak_rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1).map(str::to_string))
        })
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

#[cfg(target_os = "linux")]
#[test]
fn stderr_without_newlines_costs_no_memory() {
    let spec = command("stderr_flood.py", Some(120.0), &[("FLOOD_MB", "512")]);
    let ctx = Context {
        spec_dir: workers(),
        log_dir: None,
        jobs: 1,
    };
    let obj = CommandObjective::new(&spec, &ctx).unwrap();
    let before = peak_rss_kib();
    let r = obj.evaluate(&one_param(), 1);
    let grown = peak_rss_kib().saturating_sub(before);
    assert_eq!(r.map(|e| e.y).ok(), Some(1.5));
    // 512 MiB went through; a buffered line would hold all of it.
    assert!(grown < 200 << 10, "peak RSS grew by {} MiB", grown >> 10);
}

#[cfg(target_os = "linux")]
fn alive(pid: &str) -> bool {
    // A zombie still has a /proc entry; its state letter is Z.
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| !s.contains(") Z "))
}

/// A worker that never reads its stdin does not notice its pipe closing; it must still go
/// when spotlang is killed, whatever the signal.
#[cfg(target_os = "linux")]
#[test]
fn a_deaf_worker_dies_with_spotlang_in() {
    for signal in [libc::SIGKILL, libc::SIGTERM, libc::SIGINT] {
        let t = tempfile::tempdir().unwrap();
        let pid_file = t.path().join("pid");
        let spec = format!(
            r#"
[experiment]
name = "deaf"
objective = "command"

[objective]
command = [{py:?}, {script:?}]
env = {{ DEAF_PID_FILE = {pid:?} }}

[tunevars.x]
type = "numeric"
lower = -1
upper = 1

[control]
fun_evals = 12
"#,
            py = python(),
            script = workers().join("deaf.py").display().to_string(),
            pid = pid_file.display().to_string(),
        );
        std::fs::write(t.path().join("spec.toml"), spec).unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_spotlang"))
            .args(["run", "./spec.toml", "--out", "run", "-q"])
            .current_dir(t.path())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("the binary starts");
        let start = Instant::now();
        let pid = loop {
            if let Ok(p) = std::fs::read_to_string(&pid_file) {
                break p.trim().to_string();
            }
            if start.elapsed() > Duration::from_secs(60) {
                let _ = child.kill();
                panic!("the worker never started");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        assert!(alive(&pid));
        let spot = libc::pid_t::try_from(child.id()).unwrap();
        // SAFETY: kill(2) on our own child's pid, which is not reaped yet.
        unsafe {
            libc::kill(spot, signal);
        }
        if signal == libc::SIGINT {
            // The first Ctrl-C lets running evaluations finish, which a deaf worker never
            // does; the second stops at once.
            std::thread::sleep(Duration::from_millis(500));
            // SAFETY: as above; the child has not been waited for.
            unsafe {
                libc::kill(spot, signal);
            }
        }
        wait_bounded(&mut child, Duration::from_secs(30));
        let start = Instant::now();
        while alive(&pid) && start.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(20));
        }
        assert!(
            !alive(&pid),
            "signal {signal}: worker {pid} outlived spotlang"
        );
    }
}

// ---- output and diagnostics ---------------------------------------------------------------

#[cfg(unix)]
#[test]
fn output_that_cannot_be_written_is_no_panic() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("spec.toml"), BRANIN).unwrap();
    let commands: [&[&str]; 4] = [
        &["plan", "spec.toml"],
        &["schema"],
        &["explain", "spotlang::limit::exceeded"],
        &["fmt", "spec.toml", "--to", "spot"],
    ];
    for args in commands {
        // A pipe whose reader is gone before the command writes anything.
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = Command::new(env!("CARGO_BIN_EXE_spotlang"))
            .args(args)
            .current_dir(t.path())
            .stdout(writer)
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(0), "{args:?}: {}", stderr(&out));
        assert!(
            !stderr(&out).contains("panicked"),
            "{args:?}: {}",
            stderr(&out)
        );
        // A full device.
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_spotlang"))
            .args(args)
            .current_dir(t.path())
            .stdout(full)
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        let err = stderr(&out);
        assert!(
            !err.contains("panicked") && err.contains("cannot write"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn a_label_far_along_one_line_renders() {
    let src = format!(
        "validation = {{{}bogus = 1 }}\n{BRANIN}",
        " ".repeat(70_000)
    );
    let out = compile_str(&src, Format::Toml);
    assert!(out.has_errors());
    let text = render(&out.diags, "long.toml", &src, false);
    assert!(text.contains("spotlang::key::unknown"), "{text}");
    assert!(text.contains("bogus"), "{text}");
    assert!(
        text.len() < 10_000,
        "the long line is cut: {} bytes",
        text.len()
    );
}

#[test]
fn control_characters_never_reach_the_terminal() {
    let src = BRANIN.replace("name = \"quick\"", "name = \"a\\u001b[2Jb\"");
    let out = compile_str(&src, Format::Toml);
    assert!(
        out.diags
            .iter()
            .any(|d| d.code == Code::ValueControlCharacter)
    );
    // A raw escape in the source is shown escaped too.
    let raw = format!("{BRANIN}\n[control2]\n# \u{1b}[31m red\n");
    for (s, o) in [(&src, out), (&raw, compile_str(&raw, Format::Toml))] {
        let text = render(&o.diags, "e.toml", s, false);
        assert!(!o.diags.is_empty());
        assert!(!text.contains('\u{1b}'), "{text:?}");
    }
}

#[test]
fn formula_like_text_cells_are_guarded_in_results_csv() {
    let src = r#"
[experiment]
name = "csv"
objective = "command"

[objective]
command = ["python3", "w.py"]

[tunevars.act]
type = "factor"
levels = ["=HYPERLINK(\"http://x\")", "+1", "@SUM(A1)", "relu"]

[tunevars.x]
type = "numeric"
lower = -1
upper = 1

[control]
fun_evals = 12
"#;
    let plan = compile_str(src, Format::Toml).plan.expect("compiles");
    let mk = |eval: usize, act: &str, x: f64| {
        let mut params = Params::new();
        params.insert("act".into(), Value::Str(act.into()));
        params.insert("x".into(), Value::Num(x));
        spotlang::journal::Record {
            eval,
            phase: spotlang::journal::Phase::Tune,
            iteration: 0,
            config: None,
            x: vec![0.0, x],
            params,
            seed: 1,
            y: Some(-2.5),
            status: spotlang::journal::Status::Ok,
            error: None,
            seconds: 0.1,
            info: None,
        }
    };
    let records = vec![
        mk(0, "=HYPERLINK(\"http://x\")", -0.5),
        mk(1, "+1", 0.5),
        mk(2, "@SUM(A1)", 0.5),
        mk(3, "relu", 0.5),
    ];
    let csv = spotlang::report::csv::results_csv(&plan, &records);
    let cells: Vec<&str> = csv.lines().skip(1).collect();
    assert!(cells[0].contains(r#""'=HYPERLINK(""http://x"")""#), "{csv}");
    assert!(cells[1].contains(",'+1,"), "{csv}");
    assert!(cells[2].contains(",'@SUM(A1),"), "{csv}");
    assert!(cells[3].contains(",relu,"), "{csv}");
    // Numbers stay numbers.
    assert!(
        cells[0].contains(",-2.5,") && cells[0].contains(",-0.5"),
        "{csv}"
    );
}

// ---- sizes the checker refuses ---------------------------------------------------------------

fn limit_refused(src: &str) -> bool {
    let out = compile_str(src, Format::Toml);
    out.plan.is_none() && out.diags.iter().any(|d| d.code == Code::LimitExceeded)
}

#[test]
fn sizes_that_cannot_run_are_diagnostics() {
    let cmd = BRANIN.replace(
        "objective = \"branin\"",
        "objective = \"command\"\n\n[objective]\ncommand = [\"python3\", \"w.py\"]\ntimeout = 1e300",
    );
    assert!(limit_refused(&cmd), "timeout = 1e300");
    let wide = BRANIN
        .replace("lower = -5", "lower = -1e308")
        .replace("upper = 10", "upper = 1e308");
    assert!(limit_refused(&wide), "bounds ±1e308");
    // A command objective has no domain of its own to catch this.
    let pow = cmd.replace("timeout = 1e300", "").replace(
        "lower = -5\nupper = 10",
        "lower = 0\nupper = 400\ntransform = \"10^x\"",
    );
    assert!(
        limit_refused(&pow),
        "10^400 is infinite in the natural scale"
    );
    let flat = BRANIN.replace(
        "fun_evals = 12",
        &format!("fun_evals = \"12{}\"", " + 0".repeat(50_000)),
    );
    assert!(limit_refused(&flat), "a flat expression of 50,000 terms");
    let reps = BRANIN.replace(
        "fun_evals = 12",
        "fun_evals = 12\nnoise = true\nreplicates = 1000000000000",
    );
    assert!(limit_refused(&reps), "replicates = 10^12");
    let size = BRANIN
        .replace("fun_evals = 12", "fun_evals = 1000000000")
        .replace("size = 10", "size = 1000000000");
    assert!(limit_refused(&size), "design.size = 10^9");
    let batch = BRANIN.replace("fun_evals = 12", "fun_evals = 12\nbatch = 1000000");
    assert!(limit_refused(&batch), "batch = 10^6");
    let mut many = String::from(
        "[experiment]\nname = \"w\"\nobjective = \"command\"\n\n[objective]\ncommand = [\"python3\", \"w.py\"]\n",
    );
    for i in 0..10_000 {
        many.push_str(&format!(
            "[tunevars.x{i}]\ntype = \"numeric\"\nlower = 0\nupper = 1\n"
        ));
    }
    let out = compile_str(&many, Format::Toml);
    assert!(out.diags.iter().any(|d| d.code == Code::LimitExceeded));
    assert!(out.diags.len() < 5, "one diagnostic, not one per variable");
    // The spec the limits were written around still compiles.
    assert!(compile_str(BRANIN, Format::Toml).plan.is_some());
}

#[test]
fn command_line_seeds_obey_the_spec_range() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("spec.toml"), BRANIN).unwrap();
    for flag in ["--seed", "--seed-fun"] {
        let out = spotlang_in(
            t.path(),
            &[
                "run",
                "spec.toml",
                "--out",
                "run",
                flag,
                "9223372036854775808",
            ],
        );
        assert_eq!(out.status.code(), Some(2), "{flag}: {}", stderr(&out));
        assert!(!t.path().join("run").exists());
    }
}

/// A batch larger than the budget's room proposes only what fits; the result is the one the
/// smaller batch gives.
#[test]
fn a_batch_beyond_the_budget_gives_the_capped_result() {
    let run = |batch: usize| {
        let t = tempfile::tempdir().unwrap();
        let src = BRANIN.replace(
            "fun_evals = 12",
            &format!("fun_evals = 12\nbatch = {batch}"),
        );
        std::fs::write(t.path().join("spec.toml"), src).unwrap();
        let out = spotlang_in(t.path(), &["run", "spec.toml", "--out", "run", "-q"]);
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        let recs = spotlang::journal::read(&t.path().join("run/journal.jsonl")).unwrap();
        recs.into_iter().map(|r| (r.x, r.y)).collect::<Vec<_>>()
    };
    let capped = run(2);
    assert_eq!(capped.len(), 12);
    assert_eq!(run(5000), capped);
}

/// A program's stderr is quoted in failure reasons (journal, reports, terminals): escape
/// sequences in it arrive as visible text.
#[test]
fn escape_codes_on_a_workers_stderr_are_quoted_harmlessly() {
    let mut spec = command("babble.py", Some(30.0), &[]);
    spec.argv = vec![
        python(),
        "-c".into(),
        "import sys; sys.stdin.readline(); sys.stderr.write('\\x1b[2Jboom\\n'); sys.exit(3)".into(),
    ];
    let ctx = Context {
        spec_dir: workers(),
        log_dir: None,
        jobs: 1,
    };
    let obj = CommandObjective::new(&spec, &ctx).unwrap();
    let reason = obj.evaluate(&one_param(), 1).unwrap_err().to_string();
    assert!(reason.contains("boom"), "{reason}");
    assert!(!reason.contains('\u{1b}'), "{reason:?}");
}
