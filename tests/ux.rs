//! Off the happy path, through the real binary started from a folder other than the
//! repository root: spec-relative programs, validation from elsewhere, a broken objective
//! stopping early, progress lines, Ctrl-C, `fmt --check`/`--in-place`, `check --format json`,
//! `eval` refusing unknown parameters, and the Keras example.

use spotlang::journal::{self, Phase, Status};
use std::path::PathBuf;
use std::process::{Command, Output};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

use crate::support::python;
use crate::support::spotlang_in;

/// A folder with the Python example's objective and helper, and a small spec `quad.toml`
/// naming `command` (with `{python}` replaced) and, optionally, a validation block.
fn python_project(command: &str, validation: &str, fun_evals: usize) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("tempdir");
    for f in ["quadratic.py", "spotlang_worker.py"] {
        std::fs::copy(repo().join("examples/python").join(f), dir.path().join(f)).expect("copy");
    }
    let spec = format!(
        r#"[experiment]
name = "quad"
objective = "command"

[objective]
command = {command}
timeout = 60

[tunevars.width]
type = "integer"
lower = 8
upper = 128
default = 64

[tunevars.lr]
type = "numeric"
lower = -5
upper = -1
transform = "10^x"
default = 0.001

[fixvars]
epochs = 20
activation = "relu"

[control]
fun_evals = {fun_evals}
design = {{ type = "lhd", size = 6 }}
{validation}
"#
    )
    .replace("{python}", &python());
    std::fs::write(dir.path().join("quad.toml"), spec).expect("write spec");
    dir
}

const QUAD: &str = r#"["{python}", "quadratic.py"]"#;

/// Item: `spotlang run quad.toml` from the spec's own folder (the spec's parent is the empty
/// path) finds its program, and a missing program is refused by `check` and by `run` before
/// any run folder exists.
#[test]
fn run_from_the_spec_folder_and_programs_checked_first() {
    let p = python_project(QUAD, "", 8);
    let r = spotlang_in(p.path(), &["run", "quad.toml", "--out", "run", "--quiet"]);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    let recs = journal::read(&p.path().join("run/journal.jsonl")).expect("journal");
    assert_eq!(recs.len(), 8);
    assert!(recs.iter().all(|r| r.status == Status::Ok), "{recs:?}");

    let bad = python_project(r#"["./trian.sh"]"#, "", 8);
    let elsewhere = tempfile::tempdir().expect("tempdir");
    let spec = bad.path().join("quad.toml");
    let spec = spec.to_str().expect("utf-8");
    let c = spotlang_in(elsewhere.path(), &["check", spec]);
    assert_eq!(code(&c), 1, "{}", stderr(&c));
    let err = stderr(&c);
    assert!(err.contains("spotlang::command::unrunnable"), "{err}");
    assert!(err.contains("`./trian.sh` does not exist"), "{err}");
    let out = elsewhere.path().join("run");
    let r = spotlang_in(
        elsewhere.path(),
        &["run", spec, "--out", out.to_str().expect("utf-8")],
    );
    assert_eq!(code(&r), 1);
    assert!(stderr(&r).contains("spotlang::command::unrunnable"));
    assert!(
        !out.exists(),
        "no run folder for a program that cannot start"
    );

    // A working folder that does not exist is the same kind of error, on `cwd`.
    let src = std::fs::read_to_string(bad.path().join("quad.toml")).expect("spec");
    let src = src.replace(
        r#"command = ["./trian.sh"]"#,
        &format!(
            "command = {}\ncwd = \"work\"",
            QUAD.replace("{python}", &python())
        ),
    );
    std::fs::write(bad.path().join("quad.toml"), src).expect("write");
    let c = spotlang_in(elsewhere.path(), &["check", spec]);
    assert_eq!(code(&c), 1);
    assert!(stderr(&c).contains("working directory"), "{}", stderr(&c));
}

/// Item: `spotlang validate DIR` from another folder resolves the program against the spec's
/// folder, runs failed validation evaluations again, and exits non-zero when some fail.
#[test]
fn validate_from_elsewhere_retries_failures_and_reports_them() {
    let p = python_project(QUAD, "[validation]\nreplicates = 2\n", 8);
    let r = spotlang_in(p.path(), &["run", "quad.toml", "--out", "run", "--quiet"]);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    let run = p.path().join("run");
    let journal_path = run.join("journal.jsonl");
    // Poison the folder as a validation from the wrong folder used to: every validation
    // evaluation failed.
    let text = std::fs::read_to_string(&journal_path).expect("journal");
    let mut lines = Vec::new();
    for line in text.lines() {
        let mut v: serde_json::Value = serde_json::from_str(line).expect("json");
        if v["phase"] == "validate" {
            v["status"] = "failed".into();
            v["y"] = serde_json::Value::Null;
            v["error"] = "cannot start `python3`".into();
        }
        lines.push(serde_json::to_string(&v).expect("json"));
    }
    std::fs::write(&journal_path, lines.join("\n") + "\n").expect("write");

    let elsewhere = tempfile::tempdir().expect("tempdir");
    let dir = run.to_str().expect("utf-8");
    let v = spotlang_in(elsewhere.path(), &["validate", dir, "-j", "2"]);
    assert_eq!(code(&v), 0, "{}", stderr(&v));
    let err = stderr(&v);
    assert!(
        err.contains("4 failed evaluations of an earlier session run again"),
        "{err}"
    );
    assert!(err.contains("tuned configuration (best by mean"), "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).expect("summary"))
            .expect("json");
    assert_eq!(summary["validation"]["table_11_2"]["tuned"]["n"], 2);
    assert_eq!(summary["validation"]["tuned_failures"], 0);
    assert_eq!(summary["validation"]["default_failures"], 0);

    // A validation whose evaluations fail says so with its exit status.
    let p = python_project(
        QUAD,
        "[validation]\nreplicates = 2\nfixvars = { epochs = 0 }\n",
        8,
    );
    let r = spotlang_in(p.path(), &["run", "quad.toml", "--out", "run", "--quiet"]);
    assert_eq!(code(&r), 1, "{}", stderr(&r));
    assert!(
        stderr(&r).contains("validation: 4 of 4 evaluations failed"),
        "{}",
        stderr(&r)
    );
}

/// Item: a broken objective (a typo in the module name) stops the run after
/// `stop_after_failures` failures, each reason printed as it happens, exit status 1.
#[test]
fn a_broken_objective_stops_early_with_its_reason() {
    let p = python_project(
        r#"["{python}", "spotlang_worker.py", "quadratc:objective"]"#,
        "",
        40,
    );
    let r = spotlang_in(p.path(), &["run", "quad.toml", "--out", "run"]);
    assert_eq!(code(&r), 1, "{}", stderr(&r));
    let err = stderr(&r);
    assert_eq!(
        err.matches("failed (initial design)").count(),
        5,
        "one line per failure: {err}"
    );
    assert!(
        err.contains("quadratc"),
        "the reason names the module: {err}"
    );
    assert!(err.contains("stop_after_failures"), "{err}");
    let recs = journal::read(&p.path().join("run/journal.jsonl")).expect("journal");
    assert_eq!(recs.len(), 5, "stopped after 5 of 40");
    assert!(recs.iter().all(|r| r.status == Status::Failed));

    // 0 turns it off: the whole budget is spent (and journalled).
    let src = std::fs::read_to_string(p.path().join("quad.toml")).expect("spec");
    let src = src.replace("fun_evals = 40", "fun_evals = 8\nstop_after_failures = 0");
    std::fs::write(p.path().join("quad.toml"), src).expect("write");
    let r = spotlang_in(p.path(), &["run", "quad.toml", "--out", "run0", "--quiet"]);
    let recs = journal::read(&p.path().join("run0/journal.jsonl")).expect("journal");
    assert_eq!(recs.len(), 8, "{}", stderr(&r));
}

/// The numbers after "best " in progress lines.
fn bests(err: &str) -> Vec<f64> {
    err.lines()
        .filter(|l| l.contains(" evaluations (") && l.contains(", best "))
        .filter_map(|l| l.split(", best ").nth(1))
        .filter_map(|rest| rest.split([',', ' ']).next())
        .filter_map(|v| v.parse().ok())
        .collect()
}

/// Item: without a terminal, one progress line per evaluation (the initial design included),
/// with the best value so far, which never gets worse and is the journal's best at the end.
#[test]
fn progress_lines_without_a_terminal() {
    let dir = tempfile::tempdir().expect("tempdir");
    let spec = dir.path().join("b.toml");
    std::fs::write(
        &spec,
        "[experiment]\nname = \"b\"\nobjective = \"branin\"\n\n[tunevars.x1]\ntype = \"numeric\"\n\
         lower = -5\nupper = 10\n\n[tunevars.x2]\ntype = \"numeric\"\nlower = 0\nupper = 15\n\n\
         [control]\nfun_evals = 14\ndesign = { size = 10 }\n",
    )
    .expect("write");
    let r = spotlang_in(dir.path(), &["run", "b.toml", "--out", "run"]);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    let err = stderr(&r);
    let design = err.matches("evaluations (initial design)").count();
    assert_eq!(design, 10, "{err}");
    let b = bests(&err);
    assert_eq!(b.len(), 14, "{err}");
    assert!(
        b.windows(2).all(|w| w[1] <= w[0]),
        "best so far never rises: {b:?}"
    );
    let recs = journal::read(&dir.path().join("run/journal.jsonl")).expect("journal");
    let best = recs
        .iter()
        .filter_map(|r| r.y)
        .fold(f64::INFINITY, f64::min);
    let last = *b.last().expect("lines");
    assert!(
        (last - best).abs() <= 1e-5 * best.abs().max(1.0),
        "{last} vs {best}"
    );
    // Every evaluation's best is the minimum of the journal so far.
    let mut so_far = f64::INFINITY;
    for (r, shown) in recs.iter().zip(&b) {
        so_far = so_far.min(r.y.unwrap_or(f64::INFINITY));
        assert!(
            (so_far - shown).abs() <= 1e-5 * so_far.abs().max(1.0),
            "{so_far} vs {shown}"
        );
    }
    // One summary: the best configuration is printed once, rounded for reading.
    let out = String::from_utf8_lossy(&r.stdout);
    assert_eq!(
        out.matches("Best configuration by mean").count(),
        1,
        "{out}"
    );
    assert!(!out.contains("best evaluation: y ="), "{out}");
    // A resumed, finished run replays: one line says so, none per evaluation.
    let r = spotlang_in(dir.path(), &["run", "b.toml", "--out", "run"]);
    let err = stderr(&r);
    assert_eq!(bests(&err).len(), 0, "{err}");
    assert!(err.contains("resuming"), "{err}");
}

/// Item: Ctrl-C ends the session with a message saying how to resume, state.json says
/// `interrupted`, and the resumed run finishes.
#[cfg(unix)]
#[test]
fn ctrl_c_interrupts_and_says_how_to_resume() {
    let p = python_project(QUAD, "", 30);
    let slow = "import time\nfrom quadratic import objective as fast\n\
                def objective(params, seed):\n    time.sleep(0.15)\n    return fast(params, seed)\n";
    std::fs::write(p.path().join("slow.py"), slow).expect("write");
    let src = std::fs::read_to_string(p.path().join("quad.toml")).expect("spec");
    let src = src.replace(
        r#""quadratic.py"]"#,
        r#""spotlang_worker.py", "slow:objective"]"#,
    );
    std::fs::write(p.path().join("quad.toml"), src).expect("write");
    let child = Command::new(env!("CARGO_BIN_EXE_spotlang"))
        .args(["run", "quad.toml", "--out", "run"])
        .current_dir(p.path())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("starts");
    let journal_path = p.path().join("run/journal.jsonl");
    let t0 = std::time::Instant::now();
    while journal::read(&journal_path).map_or(0, |r| r.len()) < 3 {
        assert!(t0.elapsed().as_secs() < 60, "no progress");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // SAFETY: a plain kill(2) on our own child.
    unsafe {
        libc::kill(child.id() as i32, libc::SIGINT);
    }
    let out = child.wait_with_output().expect("exits");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(
        err.contains("Resume with: spotlang run quad.toml --out run"),
        "{err}"
    );
    let state: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(p.path().join("run/state.json")).expect("state"),
    )
    .expect("json");
    assert_eq!(state["status"], "interrupted");
    let done = journal::read(&journal_path).expect("journal").len();
    assert!(done < 30, "stopped early ({done})");
    let r = spotlang_in(p.path(), &["run", "quad.toml", "--out", "run", "--quiet"]);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    assert_eq!(journal::read(&journal_path).expect("journal").len(), 30);
}

/// Issue: `validate` on an interrupted run says it validates the best so far; once the run
/// resumed and found another best, `validate` redoes the tuned arm instead of refusing.
#[test]
fn validate_follows_a_resumed_run() {
    let p = python_project(QUAD, "[validation]\nreplicates = 2\n", 16);
    let dir = p.path().join("run");
    let dir_s = dir.to_str().expect("utf-8");
    // Tune only the initial design (an interrupted run), then validate.
    let r = spotlang_in(p.path(), &["run", "quad.toml", "--out", "run", "--quiet"]);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    // Make the folder look interrupted after the design: keep the 6 design records and state.
    let journal_path = dir.join("journal.jsonl");
    let text = std::fs::read_to_string(&journal_path).expect("journal");
    let design: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("\"phase\":\"tune\"") && l.contains("\"iteration\":0"))
        .collect();
    assert_eq!(design.len(), 6);
    std::fs::write(&journal_path, design.join("\n") + "\n").expect("write");
    let state_path = dir.join("state.json");
    let mut state: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&state_path).expect("state")).expect("json");
    state["status"] = "interrupted".into();
    state["termination"] = serde_json::Value::Null;
    state["evaluations"] = 6.into();
    std::fs::write(&state_path, state.to_string()).expect("write");
    let elsewhere = tempfile::tempdir().expect("tempdir");
    let v = spotlang_in(elsewhere.path(), &["validate", dir_s]);
    assert_eq!(code(&v), 0, "{}", stderr(&v));
    assert!(
        stderr(&v).contains("tuning has not finished (6 of 16 evaluations)"),
        "{}",
        stderr(&v)
    );
    let before = journal::read(&journal_path).expect("journal");
    let tuned_before = before
        .iter()
        .find(|r| r.phase == Phase::Validate && r.config.as_deref() == Some("tuned"))
        .map(|r| r.x.clone())
        .expect("validated");
    // Resume: tuning goes on from the journal; the validation follows the final best.
    let r = spotlang_in(p.path(), &["run", "quad.toml", "--out", "run", "--quiet"]);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    let after = journal::read(&journal_path).expect("journal");
    let plan: spotlang::plan::Plan =
        serde_json::from_str(&std::fs::read_to_string(dir.join("plan.json")).expect("plan"))
            .expect("plan json");
    let best = spotlang::analysis::best::best_by_mean(&after, &plan.control).expect("best");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary"))
            .expect("json");
    assert_eq!(summary["validation"]["table_11_2"]["tuned"]["n"], 2);
    if best.x != tuned_before {
        // The tuned arm was run again for the new best; `validate` accepts the folder.
        let v = spotlang_in(elsewhere.path(), &["validate", dir_s]);
        assert_eq!(code(&v), 0, "{}", stderr(&v));
    }
    let v = spotlang_in(elsewhere.path(), &["validate", dir_s]);
    assert_eq!(code(&v), 0, "{}", stderr(&v));
}

/// Item: `fmt --check` and `fmt --in-place`, on specs with a comment on every line, in both
/// syntaxes; `fmt` formats a spec with a semantic error.
#[test]
fn fmt_check_in_place_and_comments_everywhere() {
    let dir = tempfile::tempdir().expect("tempdir");
    let toml = "# head\n[experiment]  # e\nname = \"c\"  # n\nobjective = \"branin\"  # o\n\n\
                [tunevars.x1]  # first var\ntype = \"numeric\"  # t\nlower = -5  # l\nupper = 10  # u\n\n\
                [tunevars.x2]  # second var\ntype = \"numeric\"  # t2\nlower = 0  # l2\nupper = 15  # u2\n\n\
                [control]  # c\nfun_evals = 20  # f\n";
    let spot = "# head\nexperiment c {  # e\n  objective branin  # o\n  tune x1 : numeric [-5, 10]  # first var\n  \
                tune x2 : numeric [0, 15]  # second var\n  control {  # c\n    fun_evals = 20  # f\n  }  # end c\n}  # end\n";
    for (name, src) in [("c.toml", toml), ("c.spot", spot)] {
        let path = dir.path().join(name);
        std::fs::write(&path, src).expect("write");
        let p = path.to_str().expect("utf-8");
        let r = spotlang_in(dir.path(), &["fmt", p]);
        assert_eq!(code(&r), 0, "{}", stderr(&r));
        let out = String::from_utf8_lossy(&r.stdout).into_owned();
        for c in src
            .lines()
            .filter_map(|l| l.split_once("# ").map(|(_, c)| c))
        {
            assert_eq!(
                out.matches(&format!("# {c}\n")).count(),
                1,
                "{name}: `# {c}` once in\n{out}"
            );
        }
        // The trailing comments of the first variable stay on its line.
        let first = out.lines().find(|l| l.contains("first var")).expect("kept");
        assert!(first.contains("x1"), "{name}: {first}");
        // A comment after a closing brace stays on that brace's line.
        if name == "c.spot" {
            let lines: Vec<&str> = out.lines().collect();
            assert!(lines.contains(&"  }  # end c"), "{out}");
            assert_eq!(lines.last(), Some(&"}  # end"), "{out}");
        }
        // Formatting is idempotent, and --check / --in-place agree with it.
        std::fs::write(&path, &out).expect("write");
        let again = spotlang_in(dir.path(), &["fmt", p]);
        assert_eq!(String::from_utf8_lossy(&again.stdout), out, "{name}");
        assert_eq!(code(&spotlang_in(dir.path(), &["fmt", "--check", p])), 0);
        std::fs::write(&path, src.replace("  #", " #")).expect("write");
        let c = spotlang_in(dir.path(), &["fmt", "--check", p]);
        assert_eq!(code(&c), 1, "{name}: {}", stderr(&c));
        assert!(stderr(&c).contains("not formatted"));
        assert_eq!(code(&spotlang_in(dir.path(), &["fmt", "--in-place", p])), 0);
        assert_eq!(std::fs::read_to_string(&path).expect("read"), out, "{name}");
    }
    // The comment in a `.spot` command block stays once, where it was.
    let cmd = "experiment c {\n  objective command {\n    # the program\n    run = [\"python3\", \"t.py\"]  # glue\n  }\n  \
               tune x1 : numeric [0, 1]\n}\n";
    let path = dir.path().join("cmd.spot");
    std::fs::write(&path, cmd).expect("write");
    let r = spotlang_in(dir.path(), &["fmt", path.to_str().expect("utf-8")]);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    let out = String::from_utf8_lossy(&r.stdout);
    assert_eq!(out.matches("# the program").count(), 1, "{out}");
    assert_eq!(out.matches("# glue").count(), 1, "{out}");
    let program = out
        .lines()
        .position(|l| l.contains("# the program"))
        .expect("kept");
    let run = out.lines().position(|l| l.contains("run =")).expect("run");
    assert_eq!(program + 1, run, "{out}");
    // … and so does a comment on the block's closing line, also when converted to TOML.
    let closed = cmd.replace("  }\n  tune", "  }  # end of the command\n  tune");
    std::fs::write(&path, &closed).expect("write");
    let r = spotlang_in(dir.path(), &["fmt", path.to_str().expect("utf-8")]);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    let out = String::from_utf8_lossy(&r.stdout);
    assert!(
        out.lines().any(|l| l == "  }  # end of the command"),
        "{out}"
    );
    assert_eq!(out.matches("# end of the command").count(), 1, "{out}");
    let r = spotlang_in(
        dir.path(),
        &["fmt", path.to_str().expect("utf-8"), "--to", "toml"],
    );
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    let toml_out = String::from_utf8_lossy(&r.stdout);
    assert_eq!(
        toml_out.matches("# end of the command").count(),
        1,
        "{toml_out}"
    );
    // A semantic error (a default out of bounds) does not stop the formatter.
    let path = dir.path().join("sem.toml");
    std::fs::write(
        &path,
        "[experiment]\nname = \"s\"\nobjective = \"branin\"\n[tunevars.x1]\ntype = \"numeric\"\nlower = 0\nupper = 1\ndefault = 7\n",
    )
    .expect("write");
    let r = spotlang_in(dir.path(), &["fmt", path.to_str().expect("utf-8")]);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    assert!(String::from_utf8_lossy(&r.stdout).contains("default = 7"));
}

/// Item: `check --format json` for editors and CI.
#[test]
fn check_json_for_editors() {
    let bad = repo().join("tests/bad-specs/bounds-inverted.toml");
    let good = repo().join("specs/branin.toml");
    let elsewhere = tempfile::tempdir().expect("tempdir");
    let r = spotlang_in(
        elsewhere.path(),
        &[
            "check",
            "--format",
            "json",
            good.to_str().expect("utf-8"),
            bad.to_str().expect("utf-8"),
        ],
    );
    assert_eq!(code(&r), 1);
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).expect("JSON on stdout");
    let files = v["files"].as_array().expect("files");
    assert_eq!(files.len(), 2);
    assert_eq!(files[0]["ok"], true);
    assert_eq!(files[0]["diagnostics"].as_array().map(Vec::len), Some(0));
    assert_eq!(files[1]["ok"], false);
    let d = &files[1]["diagnostics"][0];
    assert_eq!(d["code"], "spotlang::bounds::inverted");
    assert_eq!(d["level"], "error");
    let src = std::fs::read_to_string(&bad).expect("read");
    let line = d["labels"][0]["line"].as_u64().expect("line") as usize;
    let start = d["labels"][0]["start"].as_u64().expect("start") as usize;
    assert_eq!(src[..start].matches('\n').count() + 1, line);
    assert!(d["help"].is_string() || d["help"].is_null());
    let missing = spotlang_in(
        elsewhere.path(),
        &["check", "--format", "json", "nope.toml"],
    );
    assert_eq!(code(&missing), 2);
    let v: serde_json::Value = serde_json::from_slice(&missing.stdout).expect("JSON");
    assert_eq!(
        v["files"][0]["diagnostics"][0]["code"],
        "spotlang::file::unreadable"
    );
}

/// Item: `eval` refuses parameters the objective does not take.
#[test]
fn eval_refuses_unknown_parameters() {
    let elsewhere = tempfile::tempdir().expect("tempdir");
    let ok = spotlang_in(elsewhere.path(), &["eval", "branin", "x1=1", "x2=2"]);
    assert_eq!(code(&ok), 0, "{}", stderr(&ok));
    for bad in [["x1=1", "x3=2"], ["x1=1", "y=2"], ["x0=1", "x2=2"]] {
        let r = spotlang_in(elsewhere.path(), &["eval", "branin", bad[0], bad[1]]);
        assert_eq!(code(&r), 2, "{bad:?}: {}", stderr(&r));
        assert!(stderr(&r).contains("has no parameter"), "{}", stderr(&r));
    }
}

/// Item: a changed spec is refused listing the keys the user changed before the derived ones.
#[test]
fn plan_mismatch_lists_user_keys_first() {
    let dir = tempfile::tempdir().expect("tempdir");
    let spec = "[experiment]\nname = \"b\"\nobjective = \"branin\"\n[tunevars.x1]\ntype = \"numeric\"\n\
                lower = -5\nupper = 10\n[tunevars.x2]\ntype = \"numeric\"\nlower = 0\nupper = 15\n\
                [control]\nfun_evals = 12\ndesign = { size = 10 }\n";
    std::fs::write(dir.path().join("b.toml"), spec).expect("write");
    let r = spotlang_in(dir.path(), &["run", "b.toml", "--out", "run", "--quiet"]);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    std::fs::write(
        dir.path().join("b.toml"),
        spec.replace("size = 10", "size = 9"),
    )
    .expect("write");
    let r = spotlang_in(dir.path(), &["run", "b.toml", "--out", "run", "--quiet"]);
    assert_eq!(code(&r), 1);
    let err = stderr(&r);
    let user = err
        .find("control.design.size: 10 → 9")
        .expect("the user's change");
    let derived = err.find("budget.").expect("a derived change");
    assert!(user < derived, "{err}");
    assert!(err.contains("(follows from the above)"), "{err}");
}

/// Item: the Keras example is runnable: it checks, and its worker answers (with TensorFlow
/// a short training; without it, an error reply that names TensorFlow).
#[test]
fn keras_example_is_runnable() {
    let ex = repo().join("examples/python/keras_ddpg");
    let elsewhere = tempfile::tempdir().expect("tempdir");
    let c = spotlang_in(
        elsewhere.path(),
        &["check", ex.join("ddpg_keras.toml").to_str().expect("utf-8")],
    );
    assert_eq!(code(&c), 0, "{}", stderr(&c));
    let mut child = Command::new(python())
        .arg("ddpg_worker.py")
        .current_dir(&ex)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("python starts");
    let request = r#"{"id": 1, "params": {"num_hidden": 8, "critic_lr": 0.002, "actor_lr": 0.001, "gamma": 0.99, "tau": 0.005, "activation": "relu", "max_episodes": 1}, "seed": 1}"#;
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().expect("stdin");
        writeln!(stdin, "{request}").expect("write");
    }
    let out = child.wait_with_output().expect("exits");
    let reply: serde_json::Value = serde_json::from_str(
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .next()
            .expect("a reply line"),
    )
    .expect("a JSON reply");
    assert_eq!(reply["id"], 1);
    let has_tf = Command::new(python())
        .args(["-c", "import numpy, tensorflow"])
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if has_tf {
        assert!(reply["y"].is_f64(), "{reply}");
    } else {
        let e = reply["error"].as_str().expect("an error reply");
        assert!(e.contains("TensorFlow"), "{e}");
    }
}

/// `run --quiet` prints nothing on success (no progress, no summary), also when it resumes a
/// finished run; the report is written all the same.
#[test]
fn quiet_run_prints_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let spec = dir.path().join("q.toml");
    std::fs::write(
        &spec,
        "[experiment]\nname = \"q\"\nobjective = \"sphere\"\n\n[tunevars.x1]\ntype = \"numeric\"\nlower = -1\nupper = 1\n\n\
         [tunevars.x2]\ntype = \"numeric\"\nlower = -1\nupper = 1\n\n[control]\nfun_evals = 8\ndesign = { type = \"lhd\", size = 5 }\n",
    )
    .expect("write");
    let elsewhere = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("run");
    let args = [
        "run",
        spec.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
        "--quiet",
    ];
    for attempt in ["first", "resumed"] {
        let r = spotlang_in(elsewhere.path(), &args);
        assert_eq!(code(&r), 0, "{attempt}: {}", stderr(&r));
        assert!(
            r.stdout.is_empty(),
            "{attempt}: {}",
            String::from_utf8_lossy(&r.stdout)
        );
        assert!(r.stderr.is_empty(), "{attempt}: {}", stderr(&r));
        assert!(out.join("report.txt").is_file(), "{attempt}");
    }
    // Without --quiet the same command prints its summary.
    let r = spotlang_in(elsewhere.path(), &args[..4]);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    assert!(String::from_utf8_lossy(&r.stdout).contains("run folder:"));
}
