//! Experiments that grow: more budget for a finished run, warm starts from earlier runs,
//! and `spotlang plan --diff`. Every test runs the binary from a temporary folder, not the
//! repository root.

use serde_json::Value as J;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_spotlang");

/// `spotlang ARGS` in `root`.
fn spotlang(root: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(root)
        .output()
        .expect("spotlang starts")
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The journal's records of `phase`, as (eval, x, seed, y), in eval order.
fn records(dir: &Path, phase: &str) -> Vec<(u64, Vec<f64>, u64, Option<f64>)> {
    let text = std::fs::read_to_string(dir.join("journal.jsonl")).unwrap_or_default();
    let mut out: Vec<(u64, Vec<f64>, u64, Option<f64>)> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .filter_map(|l| serde_json::from_str::<J>(l).ok())
        .filter(|r| r["phase"] == phase)
        .map(|r| {
            (
                r["eval"].as_u64().unwrap_or(u64::MAX),
                r["x"]
                    .as_array()
                    .map(|a| a.iter().filter_map(J::as_f64).collect())
                    .unwrap_or_default(),
                r["seed"].as_u64().unwrap_or(0),
                r["y"].as_f64(),
            )
        })
        .collect();
    out.sort_by_key(|r| r.0);
    out
}

fn tune(dir: &Path) -> Vec<(u64, Vec<f64>, u64, Option<f64>)> {
    records(dir, "tune")
}

fn json(path: &Path) -> J {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A Branin spec under R SPOT's defaults (no control depends on the budget there).
fn branin(fun_evals: usize, noise: bool, extra: &str) -> String {
    format!(
        "[experiment]\nname = \"grow\"\nobjective = \"{}\"\n\n\
         [tunevars.x1]\ntype = \"numeric\"\nlower = -5\nupper = 10\n\n\
         [tunevars.x2]\ntype = \"numeric\"\nlower = 0\nupper = 15\n\n\
         [control]\nprofile = \"spot\"\nfun_evals = {fun_evals}\nnoise = {noise}\nseed_spot = 5\n\
         design = {{ type = \"lhd\", size = 10 }}\n\
         model = {{ type = \"kriging\", target = \"ei\" }}\n\
         optimizer = {{ type = \"de\", fun_evals = 300 }}\n{extra}",
        if noise { "branin_noisy" } else { "branin" }
    )
}

fn write(root: &Path, name: &str, text: &str) -> PathBuf {
    let p = root.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn continuing_50_to_60_equals_a_60_run() {
    let root = tempfile::tempdir().unwrap();
    let r = root.path();
    for noise in [false, true] {
        write(r, "a50.toml", &branin(50, noise, ""));
        write(r, "a60.toml", &branin(60, noise, ""));
        let reference = format!("ref-{noise}");
        ok(&spotlang(
            r,
            &["run", "a60.toml", "--out", &reference, "-q"],
        ));
        let want = tune(&r.join(&reference));
        assert_eq!(want.len(), 60);
        for jobs in ["1", "2"] {
            let dir = format!("grow-{noise}-{jobs}");
            ok(&spotlang(
                r,
                &["run", "a50.toml", "--out", &dir, "-q", "-j", jobs],
            ));
            assert_eq!(tune(&r.join(&dir)).len(), 50);
            let note = ok(&spotlang(
                r,
                &["run", "a60.toml", "--out", &dir, "-q", "-j", jobs],
            ));
            assert!(note.contains("budget raised"), "{note}");
            assert_eq!(tune(&r.join(&dir)), want, "noise {noise}, --jobs {jobs}");
            // The raise is recorded, and said in summary.json and the report.
            let budget = std::fs::read_to_string(r.join(&dir).join("budget.jsonl")).unwrap();
            assert_eq!(budget.lines().count(), 1);
            let summary = json(&r.join(&dir).join("summary.json"));
            let raise = &summary["budget_raises"][0];
            assert_eq!(raise["from"]["fun_evals"], 50);
            assert_eq!(raise["to"]["fun_evals"], 60);
            assert_eq!(raise["at_evaluations"], 50);
            assert!(raise["time"].as_str().is_some_and(|t| t.ends_with('Z')));
            assert_eq!(summary["evaluations"], 60);
            let report = std::fs::read_to_string(r.join(&dir).join("report.txt")).unwrap();
            assert!(
                report.contains("Budget raised") && report.contains("fun_evals 50"),
                "{report}"
            );
            let state = json(&r.join(&dir).join("state.json"));
            assert_eq!(state["termination"], "budget");
            // The same spec again: a plain resume that evaluates nothing.
            let again = ok(&spotlang(r, &["run", "a60.toml", "--out", &dir, "-q"]));
            assert!(!again.contains("budget raised"), "{again}");
            assert_eq!(tune(&r.join(&dir)), want);
        }
    }
}

#[test]
fn a_killed_continuation_resumes_to_the_longer_run() {
    let root = tempfile::tempdir().unwrap();
    let r = root.path();
    write(r, "a20.toml", &branin(20, false, ""));
    write(r, "a60.toml", &branin(60, false, ""));
    ok(&spotlang(r, &["run", "a60.toml", "--out", "full", "-q"]));
    let want = tune(&r.join("full"));
    ok(&spotlang(r, &["run", "a20.toml", "--out", "grow", "-q"]));
    let dir = r.join("grow");
    let mut landed = 0;
    for lines in [28usize, 40] {
        let mut child = Command::new(BIN)
            .args(["run", "a60.toml", "--out", "grow", "-q"])
            .current_dir(r)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let t0 = std::time::Instant::now();
        while tune(&dir).len() < lines && t0.elapsed().as_secs() < 60 {
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_micros(300));
        }
        let done = child.try_wait().unwrap().is_some();
        let _ = child.kill();
        let _ = child.wait();
        landed += usize::from(!done && tune(&dir).len() < 60);
    }
    assert!(
        landed > 0,
        "no kill landed before the continuation finished"
    );
    ok(&spotlang(r, &["run", "a60.toml", "--out", "grow", "-q"]));
    assert_eq!(tune(&dir), want);
    let budget = std::fs::read_to_string(dir.join("budget.jsonl")).unwrap();
    assert_eq!(budget.lines().count(), 1, "one raise, recorded once");
}

#[test]
fn lowering_the_budget_or_changing_more_is_refused() {
    let root = tempfile::tempdir().unwrap();
    let r = root.path();
    write(r, "a20.toml", &branin(20, false, ""));
    write(r, "a15.toml", &branin(15, false, ""));
    write(
        r,
        "more.toml",
        &branin(30, false, "").replace("size = 10", "size = 8"),
    );
    ok(&spotlang(r, &["run", "a20.toml", "--out", "d", "-q"]));
    let before = tune(&r.join("d"));
    let low = spotlang(r, &["run", "a15.toml", "--out", "d", "-q"]);
    assert_eq!(low.status.code(), Some(1));
    assert!(stderr(&low).contains("never lowered"), "{}", stderr(&low));
    let more = spotlang(r, &["run", "more.toml", "--out", "d", "-q"]);
    assert_eq!(more.status.code(), Some(1));
    let e = stderr(&more);
    assert!(e.contains("control.design.size: 10 → 8"), "{e}");
    assert!(e.contains("control.fun_evals: 20 → 30"), "{e}");
    assert!(!r.join("d").join("budget.jsonl").exists());
    assert_eq!(tune(&r.join("d")), before);
}

/// Under the default profile the initial design size and `exploit_last` follow the budget:
/// a continuation keeps what the old budget decided (the replay meets its journal) and then
/// goes on under the new one.
#[test]
fn default_profile_continuation_keeps_the_old_decisions() {
    let root = tempfile::tempdir().unwrap();
    let r = root.path();
    let spec = |n: usize| {
        format!(
            "[experiment]\nname = \"dp\"\nobjective = \"branin\"\n\n\
             [tunevars.x1]\ntype = \"numeric\"\nlower = -5\nupper = 10\n\n\
             [tunevars.x2]\ntype = \"numeric\"\nlower = 0\nupper = 15\n\n\
             [control]\nfun_evals = {n}\noptimizer = {{ type = \"de\", fun_evals = 300, polish = 20 }}\n"
        )
    };
    write(r, "d24.toml", &spec(24));
    write(r, "d34.toml", &spec(34));
    let p24 = json_of(&spotlang(r, &["plan", "d24.toml", "--format", "json"]));
    let p34 = json_of(&spotlang(r, &["plan", "d34.toml", "--format", "json"]));
    // The premise: exploit_last differs between the two budgets.
    assert_ne!(
        p24["control"]["model"]["exploit_last"],
        p34["control"]["model"]["exploit_last"]
    );
    ok(&spotlang(r, &["run", "d24.toml", "--out", "d", "-q"]));
    let old = tune(&r.join("d"));
    ok(&spotlang(r, &["run", "d34.toml", "--out", "d", "-q"]));
    let grown = tune(&r.join("d"));
    assert_eq!(grown.len(), 34);
    assert_eq!(&grown[..24], &old[..]);
    // Rerunning replays all 34 against both budgets' decisions without a mismatch.
    ok(&spotlang(r, &["run", "d34.toml", "--out", "d", "-q"]));
    assert_eq!(tune(&r.join("d")), grown);
}

fn json_of(out: &Output) -> J {
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{e}: {}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

#[test]
fn raising_max_time_continues_a_run_that_ran_out_of_time() {
    let root = tempfile::tempdir().unwrap();
    let r = root.path();
    write(r, "t.toml", &branin(40, false, "max_time = 0.00001\n"));
    write(r, "t50.toml", &branin(50, false, "max_time = 0.00001\n"));
    write(r, "tl.toml", &branin(50, false, "max_time = 100\n"));
    ok(&spotlang(r, &["run", "t.toml", "--out", "d", "-q"]));
    let n = tune(&r.join("d")).len();
    assert!(n < 40, "the time limit ended the run ({n} evaluations)");
    assert_eq!(
        json(&r.join("d").join("state.json"))["termination"],
        "time_limit"
    );
    // More evaluations but the same time limit: said, and nothing more runs.
    let e = ok(&spotlang(r, &["run", "t50.toml", "--out", "d", "-q"]));
    assert!(e.contains("Raise control.max_time"), "{e}");
    assert_eq!(tune(&r.join("d")).len(), n);
    let e = ok(&spotlang(r, &["run", "tl.toml", "--out", "d", "-q"]));
    assert!(e.contains("max_time 100 min"), "{e}");
    assert_eq!(tune(&r.join("d")).len(), 50);
    assert_eq!(
        json(&r.join("d").join("state.json"))["termination"],
        "budget"
    );
    let summary = json(&r.join("d").join("summary.json"));
    assert_eq!(summary["budget_raises"].as_array().map(Vec::len), Some(2));
    assert_eq!(summary["budget_raises"][1]["to"]["max_time"], 100.0);
}

#[test]
fn plan_diff_prints_the_lines_of_the_resume_refusal() {
    let root = tempfile::tempdir().unwrap();
    let r = root.path();
    write(r, "a.toml", &branin(20, false, ""));
    write(
        r,
        "b.toml",
        &branin(20, false, "batch = 2\n").replace("upper = 15", "upper = 12"),
    );
    let same = spotlang(r, &["plan", "--diff", "a.toml", "a.toml"]);
    assert_eq!(same.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&same.stdout).contains("the same plan"));
    let text = spotlang(r, &["plan", "--diff", "a.toml", "b.toml"]);
    assert_eq!(text.status.code(), Some(1));
    let text = String::from_utf8_lossy(&text.stdout).into_owned();
    assert!(text.contains("control.batch: 1 → 2"), "{text}");
    // Bounds in both scales.
    assert!(text.contains("dimensions[1].upper: 15.0 → 12.0"), "{text}");
    assert!(
        text.contains("dimensions[1].natural_upper: 15.0 → 12.0"),
        "{text}"
    );
    let j = json_of(&spotlang(
        r,
        &["plan", "--diff", "a.toml", "b.toml", "--format", "json"],
    ));
    assert_eq!(j["same"], false);
    let diffs = j["differences"].as_array().cloned().unwrap_or_default();
    let batch = diffs
        .iter()
        .find(|d| d["key"] == "control.batch")
        .expect("control.batch differs");
    assert_eq!(
        (batch["a"].clone(), batch["b"].clone()),
        (J::from(1), J::from(2))
    );
    assert_eq!(batch["derived"], false);
    assert!(diffs.iter().any(|d| d["derived"] == true));
    // A rerun into a's folder with b is refused with exactly these lines.
    ok(&spotlang(r, &["run", "a.toml", "--out", "d", "-q"]));
    let refused = stderr(&spotlang(r, &["run", "b.toml", "--out", "d", "-q"]));
    for d in &diffs {
        let line = d["line"].as_str().unwrap_or_default();
        assert!(
            refused.contains(&format!("  - {line}")),
            "{line}\n{refused}"
        );
    }
}

/// An old run folder of the `command` objective, written by hand (check never evaluates):
/// `lr` (10^x) and the factor `act`.
fn old_command_run(r: &Path) {
    write(
        r,
        "old.toml",
        "[experiment]\nname = \"old\"\nobjective = \"command\"\n\n\
         [objective]\ncommand = [\"sh\", \"-c\", \"true\"]\n\n\
         [tunevars]\nlr = { type = \"numeric\", lower = -4, upper = -1, transform = \"10^x\" }\n\
         act = { type = \"factor\", levels = [\"relu\", \"tanh\", \"swish\"] }\n\n\
         [fixvars]\nepochs = 10\n\n[control]\nfun_evals = 20\n",
    );
    let plan = spotlang(r, &["plan", "old.toml", "--format", "json"]);
    ok(&plan);
    std::fs::create_dir_all(r.join("old")).unwrap();
    std::fs::write(r.join("old/plan.json"), &plan.stdout).unwrap();
    let mut journal = String::new();
    for (i, (lr, act, y)) in [
        (0.001, "relu", 0.3),
        (0.05, "tanh", 0.2),
        (0.0005, "swish", 0.4),
        (0.002, "tanh", 0.1),
    ]
    .into_iter()
    .enumerate()
    {
        let code = ["relu", "tanh", "swish"]
            .iter()
            .position(|a| *a == act)
            .unwrap_or(0)
            + 1;
        journal.push_str(
            &serde_json::json!({
                "eval": i, "phase": "tune", "iteration": 0,
                "x": [f64::log10(lr), code as f64],
                "params": { "lr": lr, "act": act, "epochs": 10 },
                "seed": 1, "y": y, "status": "ok", "seconds": 0.1
            })
            .to_string(),
        );
        journal.push('\n');
    }
    std::fs::write(r.join("old/journal.jsonl"), journal).unwrap();
}

fn new_command_spec(tunevars: &str, fixvars: &str, objective: &str) -> String {
    format!(
        "[experiment]\nname = \"new\"\nobjective = \"{objective}\"\n\n{}\
         [tunevars]\n{tunevars}\n\n{fixvars}\
         [control]\nfun_evals = 20\nwarm_start = [\"old\"]\n",
        if objective == "command" {
            "[objective]\ncommand = [\"sh\", \"-c\", \"true\"]\n\n"
        } else {
            ""
        }
    )
}

/// `spotlang check --format json` on `spec`: (exit code, [(code, level, label start)]).
fn warm_diags(r: &Path, spec: &str) -> (Option<i32>, Vec<(String, String, u64)>) {
    write(r, "new.toml", spec);
    let out = spotlang(r, &["check", "new.toml", "--format", "json"]);
    let j = json_of(&out);
    let diags = j["files"][0]["diagnostics"]
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .map(|d| {
            (
                d["code"].as_str().unwrap_or_default().to_string(),
                d["level"].as_str().unwrap_or_default().to_string(),
                d["labels"][0]["start"].as_u64().unwrap_or(0),
            )
        })
        .collect();
    (out.status.code(), diags)
}

#[test]
fn warm_start_diagnostics_name_each_problem() {
    let root = tempfile::tempdir().unwrap();
    let r = root.path();
    old_command_run(r);
    let act = "act = { type = \"factor\", levels = [\"relu\", \"tanh\", \"swish\"] }";
    let lr = "lr = { type = \"numeric\", lower = -4, upper = -1, transform = \"10^x\" }";
    let fixed = "[fixvars]\nepochs = 10\n\n";
    let codes = |d: &[(String, String, u64)]| d.iter().map(|x| x.0.clone()).collect::<Vec<_>>();

    // The same space: no diagnostic, and the count of evaluations used.
    let same = new_command_spec(&format!("{lr}\n{act}"), fixed, "command");
    let (code, d) = warm_diags(r, &same);
    assert_eq!((code, codes(&d)), (Some(0), vec![]));
    let text = stderr(&spotlang(r, &["check", "new.toml"]));
    assert!(
        text.contains("warm start old: 4 of 4 evaluations used"),
        "{text}"
    );
    // A narrower space: the point with lr = 0.05 lies outside; labelled at the entry.
    let narrow = lr.replace("upper = -1", "upper = -2");
    let spec = new_command_spec(&format!("{narrow}\n{act}"), fixed, "command");
    let (code, d) = warm_diags(r, &spec);
    assert_eq!(code, Some(0));
    assert_eq!(codes(&d), vec!["spotlang::warm::outside_bounds"]);
    assert_eq!(d[0].1, "warning");
    let entry = spec.find("[\"old\"]").map(|i| i as u64 + 1);
    assert_eq!(Some(d[0].2), entry, "labelled at the warm_start entry");
    let text = stderr(&spotlang(r, &["check", "new.toml"]));
    assert!(text.contains("3 of 4 evaluations used"), "{text}");
    let j = json_of(&spotlang(r, &["check", "new.toml", "--format", "json"]));
    assert_eq!(j["files"][0]["warm_start"][0]["used"], 3);
    assert_eq!(j["files"][0]["warm_start"][0]["evaluations"], 4);
    // A removed factor level.
    let fewer = act.replace(", \"swish\"", "");
    let (code, d) = warm_diags(
        r,
        &new_command_spec(&format!("{lr}\n{fewer}"), fixed, "command"),
    );
    assert_eq!(code, Some(0));
    assert_eq!(codes(&d), vec!["spotlang::warm::level_removed"]);
    // A renamed variable: the old one is gone (warning), the new one has no value (error).
    let renamed = lr.replace("lr =", "learning_rate =");
    let (code, d) = warm_diags(
        r,
        &new_command_spec(&format!("{renamed}\n{act}"), fixed, "command"),
    );
    assert_eq!(code, Some(1));
    let mut c = codes(&d);
    c.sort();
    assert_eq!(
        c,
        vec![
            "spotlang::warm::variable_gone",
            "spotlang::warm::variable_missing"
        ]
    );
    // With a default the new variable is taken at it: a warning only.
    let with_default = format!("{}, default = 0.001 }}", renamed.trim_end_matches(" }"));
    let (code, d) = warm_diags(
        r,
        &new_command_spec(&format!("{with_default}\n{act}"), fixed, "command"),
    );
    assert_eq!(code, Some(0));
    let mut c = codes(&d);
    c.sort();
    assert_eq!(
        c,
        vec![
            "spotlang::warm::variable_default",
            "spotlang::warm::variable_gone"
        ]
    );
    // A fixed variable with another value: a warning.
    let (code, d) = warm_diags(
        r,
        &new_command_spec(
            &format!("{lr}\n{act}"),
            "[fixvars]\nepochs = 20\n\n",
            "command",
        ),
    );
    assert_eq!(
        (code, codes(&d)),
        (Some(0), vec!["spotlang::warm::fixed_differs".to_string()])
    );
    // An old tuned variable fixed now: only the old points at its value.
    let (code, d) = warm_diags(
        r,
        &new_command_spec(act, "[fixvars]\nepochs = 10\nlr = 0.001\n\n", "command"),
    );
    assert_eq!(
        (code, codes(&d)),
        (Some(0), vec!["spotlang::warm::variable_fixed".to_string()])
    );
    let text = stderr(&spotlang(r, &["check", "new.toml"]));
    assert!(text.contains("1 of 4 evaluations used"), "{text}");
    // No old point in the space: said as such.
    let away = lr.replace("lower = -4, upper = -1", "lower = -2, upper = -1.5");
    let (code, d) = warm_diags(
        r,
        &new_command_spec(&format!("{away}\n{act}"), fixed, "command"),
    );
    assert_eq!(code, Some(0));
    assert_eq!(
        codes(&d),
        vec![
            "spotlang::warm::outside_bounds",
            "spotlang::warm::nothing_used"
        ]
    );
    // A journal without its plan: mapped by name, not compared.
    std::fs::create_dir_all(r.join("bare")).unwrap();
    std::fs::copy(r.join("old/journal.jsonl"), r.join("bare/journal.jsonl")).unwrap();
    let (code, d) = warm_diags(r, &same.replace("[\"old\"]", "[\"bare/journal.jsonl\"]"));
    assert_eq!(
        (code, codes(&d)),
        (Some(0), vec!["spotlang::warm::no_plan".to_string()])
    );
    // Another objective: an error.
    let (code, d) = warm_diags(
        r,
        &new_command_spec(
            "x1 = { type = \"numeric\", lower = 0, upper = 1 }",
            "",
            "sphere",
        ),
    );
    assert_eq!(code, Some(1));
    assert!(
        codes(&d).contains(&"spotlang::warm::objective".to_string()),
        "{d:?}"
    );
    // A path that is no run.
    let (code, d) = warm_diags(r, &same.replace("[\"old\"]", "[\"old\", \"nowhere\"]"));
    assert_eq!(
        (code, codes(&d)),
        (Some(1), vec!["spotlang::warm::unreadable".to_string()])
    );
    // Every code is explained.
    for c in [
        "warm::outside_bounds",
        "warm::level_removed",
        "warm::variable_missing",
        "warm::objective",
    ] {
        let out = spotlang(r, &["explain", c]);
        ok(&out);
        assert!(String::from_utf8_lossy(&out.stdout).contains("Wrong:"));
    }
}

/// The index of the first tuning evaluation with y at most `target`, if any.
fn first_reaching(dir: &Path, target: f64) -> Option<u64> {
    tune(dir)
        .into_iter()
        .find(|r| r.3.is_some_and(|y| y <= target))
        .map(|r| r.0)
}

/// A warm-started Branin run reaches a given quality in fewer new evaluations than a cold run
/// with the same seeds and budget (a deterministic comparison, per seed).
#[test]
fn warm_started_branin_needs_fewer_new_evaluations() {
    let root = tempfile::tempdir().unwrap();
    let r = root.path();
    // The earlier run: 25 evaluations, another tuner seed.
    write(
        r,
        "old.toml",
        &branin(25, false, "").replace("seed_spot = 5", "seed_spot = 101"),
    );
    ok(&spotlang(r, &["run", "old.toml", "--out", "old", "-q"]));
    let target = 0.45; // the optimum is 0.397887
    for seed in ["5", "6", "7"] {
        write(r, "cold.toml", &branin(25, false, ""));
        write(
            r,
            "warm.toml",
            &branin(25, false, "warm_start = [\"old\"]\n"),
        );
        let (cold, warm) = (format!("cold-{seed}"), format!("warm-{seed}"));
        ok(&spotlang(
            r,
            &["run", "cold.toml", "--out", &cold, "--seed", seed, "-q"],
        ));
        let note = ok(&spotlang(
            r,
            &["run", "warm.toml", "--out", &warm, "--seed", seed, "-q"],
        ));
        assert!(
            note.contains("warm start with 25 earlier evaluations"),
            "{note}"
        );
        let w = first_reaching(&r.join(&warm), target);
        let c = first_reaching(&r.join(&cold), target);
        eprintln!("seed {seed}: warm reaches {target} at new evaluation {w:?}, cold at {c:?}");
        let w = w.expect("the warm-started run reaches the target");
        assert!(c.is_none_or(|c| w < c), "seed {seed}: warm {w}, cold {c:?}");
        // Warm-start evaluations are marked, counted apart and reported.
        assert_eq!(records(&r.join(&warm), "warm").len(), 25);
        assert_eq!(tune(&r.join(&warm)).len(), 25);
        let summary = json(&r.join(&warm).join("summary.json"));
        assert_eq!(summary["warm_start_evaluations"], 25);
        assert_eq!(summary["evaluations"], 25);
        let report = std::fs::read_to_string(r.join(&warm).join("report.txt")).unwrap();
        assert!(report.contains("Warm start: 25 evaluations"), "{report}");
    }
}

/// A warm-started run is reproducible from its own folder: `--jobs` changes nothing, and a
/// resume after the sources are gone (or changed) gives the same journal.
#[test]
fn warm_started_runs_stand_on_their_own_folder() {
    let root = tempfile::tempdir().unwrap();
    let r = root.path();
    write(
        r,
        "old.toml",
        &branin(16, false, "").replace("seed_spot = 5", "seed_spot = 9"),
    );
    ok(&spotlang(r, &["run", "old.toml", "--out", "old", "-q"]));
    write(
        r,
        "warm.toml",
        &branin(20, false, "warm_start = [\"old\"]\n").replace("lower = -5", "lower = -2"),
    );
    ok(&spotlang(
        r,
        &["run", "warm.toml", "--out", "w1", "-q", "-j", "1"],
    ));
    ok(&spotlang(
        r,
        &["run", "warm.toml", "--out", "w2", "-q", "-j", "2"],
    ));
    let want = (records(&r.join("w1"), "warm"), tune(&r.join("w1")));
    assert!(
        !want.0.is_empty() && want.0.len() < 16,
        "the narrower space drops some"
    );
    assert_eq!((records(&r.join("w2"), "warm"), tune(&r.join("w2"))), want);
    let warm = json(&r.join("w1").join("warm.json"));
    assert_eq!(warm[0]["source"], "old");
    assert_eq!(warm[0]["sha256"].as_str().map(str::len), Some(64));
    assert_eq!(warm[0]["used"], want.0.len());
    // The sources gone: a rerun resumes from the folder alone, and more budget goes on.
    std::fs::remove_dir_all(r.join("old")).unwrap();
    ok(&spotlang(r, &["run", "warm.toml", "--out", "w1", "-q"]));
    assert_eq!((records(&r.join("w1"), "warm"), tune(&r.join("w1"))), want);
    write(
        r,
        "warm30.toml",
        &std::fs::read_to_string(r.join("warm.toml"))
            .unwrap()
            .replace("fun_evals = 20", "fun_evals = 26"),
    );
    ok(&spotlang(r, &["run", "warm30.toml", "--out", "w1", "-q"]));
    let grown = tune(&r.join("w1"));
    assert_eq!(grown.len(), 26);
    assert_eq!(&grown[..20], &want.1[..]);
    assert_eq!(records(&r.join("w1"), "warm"), want.0);
}

/// A validated run continued: its old validation is set aside (its seeds follow the budget),
/// and the journal, validation included, is that of the longer run.
#[test]
fn a_validated_run_continues_and_validates_again() {
    let root = tempfile::tempdir().unwrap();
    let r = root.path();
    let spec = |n: usize| {
        branin(n, false, "")
            .replace("upper = 10\n", "upper = 10\ndefault = 2.5\n")
            .replace("upper = 15\n", "upper = 15\ndefault = 7.5\n")
            + "\n[validation]\nreplicates = 3\n"
    };
    write(r, "v14.toml", &spec(14));
    write(r, "v18.toml", &spec(18));
    ok(&spotlang(r, &["run", "v18.toml", "--out", "full", "-q"]));
    ok(&spotlang(r, &["run", "v14.toml", "--out", "grow", "-q"]));
    let old = records(&r.join("grow"), "validate");
    assert_eq!(old.len(), 6);
    ok(&spotlang(r, &["run", "v18.toml", "--out", "grow", "-q"]));
    assert_eq!(tune(&r.join("grow")), tune(&r.join("full")));
    assert_eq!(
        records(&r.join("grow"), "validate"),
        records(&r.join("full"), "validate")
    );
    let aside = std::fs::read_to_string(r.join("grow/validation-superseded.jsonl")).unwrap();
    assert_eq!(aside.lines().count(), old.len());
    let summary = json(&r.join("grow/summary.json"));
    assert_eq!(summary["validation"]["seed_start"], 19);
}
