//! The report of a hand-built run folder: every file, every table, every plot.

use crate::run_folder::{self, Toy};
use crate::support::spotlang;
use spotlang::analysis::validate;
use spotlang::report::write_all;
use std::path::Path;

/// A run folder with tuning records (some failed) and, if asked, a finished validation.
fn folder(with_validation: bool) -> tempfile::TempDir {
    let plan = run_folder::plan(with_validation);
    let dir = tempfile::tempdir().expect("tempdir");
    run_folder::write(dir.path(), &plan, &run_folder::tune_records(&plan));
    validate(&plan, dir.path(), &Toy, 2).expect("validation runs");
    write_all(dir.path()).expect("report");
    // `SPOTLANG_KEEP_REPORT=DIR cargo test report::` keeps the folders to look at.
    if let Ok(keep) = std::env::var("SPOTLANG_KEEP_REPORT") {
        let to = Path::new(&keep).join(if with_validation { "with" } else { "without" });
        std::fs::create_dir_all(to.join("plots")).expect("keep dir");
        for f in [
            "results.csv",
            "summary.json",
            "report.txt",
            "report.html",
            "plan.json",
        ] {
            std::fs::copy(dir.path().join(f), to.join(f)).expect("copy");
        }
        for e in std::fs::read_dir(dir.path().join("plots")).expect("plots") {
            let e = e.expect("entry");
            std::fs::copy(e.path(), to.join("plots").join(e.file_name())).expect("copy");
        }
    }
    dir
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// A minimal well-formedness check: every tag closes in order, attributes quoted.
fn assert_well_formed_xml(text: &str, what: &str) {
    let mut stack: Vec<String> = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find('<') {
        rest = &rest[i + 1..];
        let end = rest
            .find('>')
            .unwrap_or_else(|| panic!("{what}: unclosed tag"));
        let tag = &rest[..end];
        rest = &rest[end + 1..];
        if tag.starts_with('?') || tag.starts_with('!') {
            continue;
        }
        assert_eq!(
            tag.matches('"').count() % 2,
            0,
            "{what}: unbalanced quotes in <{tag}>"
        );
        let name: String = tag
            .trim_start_matches('/')
            .chars()
            .take_while(|c| !c.is_whitespace() && *c != '/')
            .collect();
        if tag.starts_with('/') {
            assert_eq!(
                stack.pop().as_deref(),
                Some(name.as_str()),
                "{what}: </{name}>"
            );
        } else if !tag.ends_with('/') {
            stack.push(name);
        }
    }
    assert!(stack.is_empty(), "{what}: unclosed {stack:?}");
}

/// Whether an SVG has a `<text>` element holding exactly `label` (plotters writes the content
/// on its own line).
fn has_text(svg: &str, label: &str) -> bool {
    svg.contains(&format!(">\n{label}\n</text>")) || svg.contains(&format!(">{label}</text>"))
}

fn count(text: &str, needle: &str) -> usize {
    text.matches(needle).count()
}

#[test]
fn every_file_table_and_plot_of_a_validated_run() {
    let dir = folder(true);
    let d = dir.path();
    for f in [
        "results.csv",
        "summary.json",
        "report.txt",
        "report.html",
        "plots/progress.svg",
        "plots/validation_boxplot.svg",
        "plots/parallel_coordinates.svg",
        "plots/severity.svg",
    ] {
        assert!(d.join(f).is_file(), "{f} missing");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&read(d, "summary.json")).expect("summary.json parses");
    assert_eq!(summary["evaluations"], 12);
    assert_eq!(summary["failures"], 2);
    assert_eq!(summary["seed_spot"], 7);
    assert!(summary["best_y"].is_number());
    assert!(summary["best_x"]["act"].is_string(), "factor by level name");
    assert!(
        summary["best_x"]["lr"].as_f64().expect("lr") < 0.1,
        "natural scale"
    );
    assert!(summary["best_mean"]["n"].as_u64().expect("n") >= 1);
    let v = &summary["validation"];
    assert_eq!(v["tuned"].as_array().expect("tuned").len(), 6);
    assert_eq!(v["default"].as_array().expect("default").len(), 6);
    let rows = v["table_11_2"]["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 5);
    assert_eq!(rows[2]["variable"], "gamma");
    assert!((rows[2]["default"].as_f64().expect("gamma") - 0.99).abs() < 1e-12);
    let t = &v["table_11_3"];
    for key in [
        "n",
        "mean_diff",
        "sd_diff",
        "p_value",
        "decision",
        "cutoff",
        "power",
        "cohens_d",
        "hedges_g",
        "severity",
        "sample_size",
    ] {
        assert!(!t[key].is_null(), "table_11_3.{key}");
    }
    // Default x1 = 0 vs tuned x1 near 2: the tuned configuration wins clearly.
    assert!(t["mean_diff"].as_f64().expect("x̄") > 1.0);
    assert_eq!(t["decision"], "reject");

    let text = read(d, "report.txt");
    for needle in [
        "Default and tuned configuration",
        "tuned (candidate), paired z test",
        "Best configuration by mean",
        "severity",
    ] {
        assert!(text.contains(needle), "report.txt lacks {needle}:\n{text}");
    }

    let csv = read(d, "results.csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + 12 + 12);
    let head: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(
        &head[..8],
        [
            "phase",
            "eval",
            "iteration",
            "config",
            "seed",
            "status",
            "y",
            "seconds"
        ]
    );
    for name in ["x1", "lr", "gamma", "units", "act", "episodes", "error"] {
        assert!(head.contains(&name), "column {name}");
    }
    let y = head.iter().position(|h| *h == "y").expect("y");
    let failed: Vec<&&str> = lines.iter().filter(|l| l.contains(",failed,")).collect();
    assert_eq!(failed.len(), 2);
    for l in failed {
        assert_eq!(l.split(',').nth(y), Some(""), "a failure has no value: {l}");
    }

    let progress = read(d, "plots/progress.svg");
    let boxplot = read(d, "plots/validation_boxplot.svg");
    let parallel = read(d, "plots/parallel_coordinates.svg");
    let severity = read(d, "plots/severity.svg");
    for (name, svg) in [
        ("progress", &progress),
        ("boxplot", &boxplot),
        ("parallel", &parallel),
        ("severity", &severity),
    ] {
        assert!(svg.contains("<svg"), "{name}");
        assert_well_formed_xml(svg, name);
    }
    // Progress: one dot per successful evaluation, a cross per failure, labelled axes.
    assert!(count(&progress, "<circle") >= 10);
    assert!(progress.contains("evaluation (every replicate counted)"));
    assert!(progress.contains("best so far"));
    assert!(progress.contains("failed evaluation (2"));
    // Boxplot: two filled boxes (the background is a rect too; outlines are closed paths),
    // both labels.
    let boxes = boxplot
        .lines()
        .filter(|l| l.starts_with("<rect") && l.contains("opacity=\"0.25\""))
        .count();
    assert_eq!(boxes, 2, "filled boxes");
    assert!(boxplot.contains("default (n = 6)") && boxplot.contains("tuned (n = 6)"));
    // Parallel coordinates: one polyline per configuration (6), plus best and default,
    // axes labelled with natural values and factor levels.
    assert!(
        count(&parallel, "<polyline") >= 6 + 2,
        "{}",
        count(&parallel, "<polyline")
    );
    for label in [
        "x1", "lr", "gamma", "units", "act", "swish", "sigmoid", "1e-5", "0.99", "mean y",
    ] {
        assert!(has_text(&parallel, label), "parallel axis label {label}");
    }
    assert!(parallel.contains("best by mean") && parallel.contains("rank by mean y"));
    // Severity: both panels, labelled.
    assert!(severity.contains("density of x̄") && severity.contains("discrepancy μ"));
    assert!(severity.contains("power at Δ") && severity.contains("severity at Δ"));

    let html = read(d, "report.html");
    assert_eq!(count(&html, "<svg"), 4, "all four plots inlined");
    assert!(
        !html.contains("http://") || !html.contains("<script"),
        "self-contained"
    );
    assert!(!html.contains("<script") && !html.contains("<link"));
    assert!(
        html.contains("Default and tuned configuration")
            && html.contains("tuned (candidate), paired z test")
    );
    assert_well_formed_xml(html.trim_start_matches("<!DOCTYPE html>"), "report.html");
}

#[test]
fn a_run_without_validation_has_no_validation_tables_or_plots() {
    let dir = folder(false);
    let d = dir.path();
    assert!(d.join("plots/progress.svg").is_file());
    assert!(d.join("plots/parallel_coordinates.svg").is_file());
    assert!(!d.join("plots/validation_boxplot.svg").exists());
    assert!(!d.join("plots/severity.svg").exists());
    let summary: serde_json::Value =
        serde_json::from_str(&read(d, "summary.json")).expect("parses");
    assert!(summary["validation"].is_null());
    let text = read(d, "report.txt");
    assert!(
        !text.contains("tuned (candidate), paired z test") && text.contains("No validation block")
    );
    let html = read(d, "report.html");
    assert_eq!(count(&html, "<svg"), 2);
}

#[test]
fn a_validation_without_defaults_says_why_it_cannot_run() {
    let mut plan = run_folder::plan(true);
    plan.dimensions[0].default = None;
    let dir = tempfile::tempdir().expect("tempdir");
    run_folder::write(dir.path(), &plan, &run_folder::tune_records(&plan));
    assert!(validate(&plan, dir.path(), &Toy, 1).is_err());
    write_all(dir.path()).expect("the report is still written");
    let text = read(dir.path(), "report.txt");
    assert!(
        text.contains("the validation cannot run: x1 has no default"),
        "{text}"
    );
}

#[test]
fn report_is_a_pure_function_of_plan_and_journal() {
    let dir = folder(true);
    let d = dir.path();
    let before: Vec<String> = ["summary.json", "report.html", "results.csv"]
        .iter()
        .map(|f| read(d, f))
        .collect();
    write_all(d).expect("again");
    let after: Vec<String> = ["summary.json", "report.html", "results.csv"]
        .iter()
        .map(|f| read(d, f))
        .collect();
    assert_eq!(before, after);
    // A missing plan is an error, not a panic.
    let empty = tempfile::tempdir().expect("tempdir");
    assert!(write_all(empty.path()).is_err());
    // A plan without any evaluation yet (a run killed at once) still gets a report.
    let fresh = tempfile::tempdir().expect("tempdir");
    run_folder::write(fresh.path(), &run_folder::plan(true), &[]);
    write_all(fresh.path()).expect("report of an empty journal");
    let summary: serde_json::Value =
        serde_json::from_str(&read(fresh.path(), "summary.json")).expect("parses");
    assert_eq!(summary["evaluations"], 0);
    assert!(summary["best_y"].is_null());
    assert!(read(fresh.path(), "report.txt").contains("none (no successful evaluation)"));
    assert!(fresh.path().join("plots/progress.svg").is_file());
}

const NOISY_BRANIN: &str = r#"
[experiment]
name = "branin-validated"
objective = "branin_noisy"

[tunevars.x1]
type = "numeric"
lower = -5
upper = 10
default = 0

[tunevars.x2]
type = "numeric"
lower = 0
upper = 15
default = 5

[fixvars]
noise_sd = 2

[control]
fun_evals = 30
noise = true
replicates = 2
design = { type = "lhd", size = 6, replicates = 2 }
model = { type = "kriging", target = "ei" }
optimizer = { type = "de", fun_evals = "100 * dim" }

[validation]
replicates = 5
fixvars = { noise_sd = 3 }
severity = { alpha = 0.05, beta = 0.2, delta = 5 }
"#;

/// Every file `report::write_all` derives from a run folder's plan and journal.
const DERIVED: [&str; 8] = [
    "results.csv",
    "summary.json",
    "report.txt",
    "report.html",
    "plots/progress.svg",
    "plots/validation_boxplot.svg",
    "plots/parallel_coordinates.svg",
    "plots/severity.svg",
];

/// Runs `spotlang run SPEC --out TMP/run -q`, asserts success, returns the folder.
fn run_into(spec: &std::path::Path, tmp: &tempfile::TempDir) -> std::path::PathBuf {
    let out = tmp.path().join("run");
    let (spec_s, out_s) = (spec.to_str().expect("utf-8"), out.to_str().expect("utf-8"));
    let r = spotlang(&["run", spec_s, "--out", out_s, "-q"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    out
}

/// `spotlang run` of a spec with a validation block: tuning, validation, every table and
/// plot, the HTML report; then `report` redraws the same, and `validate` resumes a cut
/// validation to the same records.
#[test]
fn spotlang_run_with_validation_produces_every_table_and_plot() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let spec = tmp.path().join("branin.toml");
    std::fs::write(&spec, NOISY_BRANIN).expect("write spec");
    let out = run_into(&spec, &tmp);
    let out_s = out.to_str().expect("utf-8");
    for f in DERIVED {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&read(&out, "summary.json")).expect("parses");
    assert_eq!(summary["evaluations"], 30);
    let v = &summary["validation"];
    assert_eq!(v["complete"], true);
    assert_eq!(v["table_11_2"]["rows"][0]["default"].as_f64(), Some(0.0));
    assert!(v["table_11_3"]["p_value"].is_number());
    let journal = spotlang::journal::read(&out.join("journal.jsonl")).expect("journal");
    let val: Vec<_> = journal
        .iter()
        .filter(|r| r.phase == spotlang::journal::Phase::Validate)
        .collect();
    assert_eq!(val.len(), 10);
    // Validation seeds start above every tuning seed (D8).
    let max_tune_seed = journal
        .iter()
        .filter(|r| r.phase == spotlang::journal::Phase::Tune)
        .map(|r| r.seed)
        .max()
        .expect("tuning records");
    assert!(val.iter().all(|r| r.seed > max_tune_seed));
    let text = read(&out, "report.txt");
    assert!(
        text.contains("Default and tuned configuration")
            && text.contains("tuned (candidate), paired z test"),
        "{text}"
    );

    // `spotlang report` redraws the same files.
    let before = read(&out, "summary.json");
    let html_before = read(&out, "report.html");
    std::fs::remove_dir_all(out.join("plots")).expect("rm plots");
    let r = spotlang(&["report", out_s]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(read(&out, "summary.json"), before);
    assert_eq!(read(&out, "report.html"), html_before);
    assert!(String::from_utf8_lossy(&r.stdout).contains("tuned (candidate), paired z test"));

    // Cut the validation in the middle; `spotlang validate` finishes it identically.
    let lines: Vec<String> = read(&out, "journal.jsonl")
        .lines()
        .map(String::from)
        .collect();
    let cut = lines.len() - 7;
    std::fs::write(out.join("journal.jsonl"), lines[..cut].join("\n") + "\n").expect("cut");
    let r = spotlang(&["validate", out_s]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(read(&out, "summary.json"), before);
}

/// `spotlang compare --format json` on two files agrees with scipy (a fixture case).
#[test]
fn spotlang_compare_agrees_with_scipy() {
    let fx: serde_json::Value =
        serde_json::from_str(include_str!("fixtures/stats/stats.json")).expect("fixture");
    let tmp = tempfile::tempdir().expect("tempdir");
    for case in fx["cases"].as_array().expect("cases") {
        let name = case["name"].as_str().expect("name");
        let write = |key: &str, csv: bool| {
            let nums: Vec<String> = case[key]
                .as_array()
                .expect("array")
                .iter()
                .map(|v| format!("{}", v.as_f64().expect("number")))
                .collect();
            let path = tmp.path().join(format!("{name}-{key}.txt"));
            let body = if csv {
                // A results.csv-like file: the y column is taken.
                let mut s = String::from("eval,y,label\n");
                for (i, n) in nums.iter().enumerate() {
                    s.push_str(&format!("{i},{n},x\n"));
                }
                s
            } else {
                nums.join("\n") + "\n"
            };
            std::fs::write(&path, body).expect("write");
            path
        };
        let (b, c) = (write("baseline", false), write("candidate", true));
        let alpha = case["alpha"].to_string();
        let beta = case["beta"].to_string();
        let delta = case["delta"].to_string();
        let mut args = vec![
            "compare",
            b.to_str().expect("utf-8"),
            c.to_str().expect("utf-8"),
            "--alpha",
            &alpha,
            "--beta",
            &beta,
            "--delta",
            &delta,
            "--format",
            "json",
        ];
        if case["dist"] == "t" {
            args.push("--t");
        }
        if case["paired"] == false {
            args.push("--unpaired");
        }
        let r = spotlang(&args);
        assert!(
            r.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        let got: serde_json::Value = serde_json::from_slice(&r.stdout).expect("json output");
        for key in [
            "mean_diff",
            "sd_diff",
            "p_value",
            "cutoff",
            "power",
            "cohens_d",
            "hedges_g",
            "severity",
            "sample_size",
        ] {
            let (g, w) = (
                got[key].as_f64().unwrap_or(f64::NAN),
                case["expect"][key].as_f64().expect("expected"),
            );
            let ok = if w.abs() < 1e-6 {
                (g - w).abs() < 1e-12
            } else {
                ((g - w) / w).abs() < 1e-8
            };
            assert!(ok, "{name} {key}: {g} vs {w}");
        }
        assert_eq!(got["decision"], case["expect"]["decision"], "{name}");
    }
    // Unequal lengths cannot be paired: a data error (exit 1), with a message.
    let a = tmp.path().join("a.txt");
    let b = tmp.path().join("b.txt");
    std::fs::write(&a, "1\n2\n3\n").expect("write");
    std::fs::write(&b, "1\n2\n").expect("write");
    let r = spotlang(&[
        "compare",
        a.to_str().expect("utf-8"),
        b.to_str().expect("utf-8"),
    ]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("equal length"));
    let r = spotlang(&["compare", "/nonexistent/a", "/nonexistent/b"]);
    assert_eq!(r.status.code(), Some(2));
}

/// Fails the default configuration (x1 = 0) on seed 14; otherwise as [`Toy`].
struct FailsOnce;

impl spotlang::objective::Objective for FailsOnce {
    fn evaluate(
        &self,
        p: &spotlang::value::Params,
        seed: u64,
    ) -> Result<spotlang::objective::Evaluation, spotlang::objective::EvalError> {
        if p["x1"].as_f64() == Some(0.0) && seed == 14 {
            panic!("default diverged on seed 14");
        }
        Toy.evaluate(p, seed)
    }
}

#[test]
fn failed_validation_runs_are_failures_not_numbers() {
    let plan = run_folder::plan(true);
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    run_folder::write(d, &plan, &run_folder::tune_records(&plan));
    validate(&plan, d, &FailsOnce, 1).expect("validation goes on after a failure");
    write_all(d).expect("report");
    let summary: serde_json::Value =
        serde_json::from_str(&read(d, "summary.json")).expect("parses");
    let v = &summary["validation"];
    assert_eq!(v["default_failures"], 1);
    assert_eq!(v["tuned_failures"], 0);
    assert!(
        v["default"][1].is_null(),
        "replicate 1 of the default failed"
    );
    assert_eq!(v["table_11_2"]["default"]["n"], 5);
    // The pair with the failure is left out of the paired statistics.
    assert_eq!(v["table_11_3"]["n"], 5);
    let boxplot = read(d, "plots/validation_boxplot.svg");
    assert!(has_text(&boxplot, "default (n = 5, 1 failed)"));
    let csv = read(d, "results.csv");
    let row = csv
        .lines()
        .find(|l| l.starts_with("validate,3,"))
        .expect("validation eval 3 (default, replicate 1)");
    assert!(
        row.contains(",failed,,") && row.contains("panicked"),
        "{row}"
    );
}

/// The committed `specs/branin.toml`, which carries a validation block, runs end to end:
/// tuning, validation against its defaults, every table and plot, the HTML report.
#[test]
fn committed_branin_spec_produces_every_table_and_plot() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let spec = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/branin.toml");
    let out = run_into(&spec, &tmp);
    for f in ["spec.toml", "plan.json", "journal.jsonl"]
        .into_iter()
        .chain(DERIVED)
    {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&read(&out, "summary.json")).expect("parses");
    assert_eq!(summary["evaluations"], 50);
    assert_eq!(summary["validation"]["complete"], true);
    // Branin's optimum is 0.397887; 50 evaluations of SPOT get close to it.
    let best = summary["best_y"].as_f64().expect("best_y");
    assert!((0.397887..0.45).contains(&best), "best_y = {best}");
    let text = read(&out, "report.txt");
    assert!(
        text.contains("Default and tuned configuration")
            && text.contains("tuned (candidate), paired z test"),
        "{text}"
    );
}

/// The committed Chapter 11 results are what the committed code derives from their journals:
/// the report of each run under `docs/ch11/` (the `spot` profile at two seed pairs, the default
/// profile) redrawn from its `plan.json` + `journal.jsonl` is byte-identical. (If the report's
/// format changes on purpose, redraw each folder with `spotlang report`.)
#[test]
fn committed_ch11_reports_are_redrawn_identically() {
    let docs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/ch11");
    for run in [".", "seeds-2-2", "default-profile"] {
        let src = docs.join(run);
        let tmp = tempfile::tempdir().expect("tempdir");
        for f in ["plan.json", "journal.jsonl"] {
            std::fs::copy(src.join(f), tmp.path().join(f))
                .unwrap_or_else(|e| panic!("docs/ch11/{run}/{f}: {e}"));
        }
        spotlang::report::write_all(tmp.path()).expect("report");
        for f in DERIVED {
            let a = std::fs::read(src.join(f)).expect("committed file");
            let b = std::fs::read(tmp.path().join(f)).expect("redrawn file");
            assert!(a == b, "docs/ch11/{run}/{f} differs from its redraw");
        }
    }
}

/// A diverged training may answer `sys.float_info.max`: the report of such a journal must
/// still be drawn, and quickly (it used to loop for ever on the progress plot's axis).
#[test]
fn huge_values_are_plotted_in_bounded_time() {
    for huge in [3e307, f64::MAX, -f64::MAX] {
        let plan = run_folder::plan(true);
        let mut records = run_folder::tune_records(&plan);
        records[2].y = Some(huge);
        records[5].y = Some(huge / 2.0);
        let dir = tempfile::tempdir().expect("tempdir");
        run_folder::write(dir.path(), &plan, &records);
        let path = dir.path().to_path_buf();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(write_all(&path).map_err(|e| e.to_string()));
        });
        let done = rx
            .recv_timeout(std::time::Duration::from_secs(60))
            .unwrap_or_else(|_| panic!("the report of a journal with y = {huge:e} hangs"));
        done.expect("report written");
        let svg = read(dir.path(), "plots/progress.svg");
        assert_well_formed_xml(&svg, "progress.svg");
        assert!(!svg.contains("NaN") && !svg.contains("inf"), "{huge:e}");
    }
}

/// The report holds the search space (names, types, bounds in both scales, transforms,
/// defaults) and the controls; the verdict box is green only when the tuned configuration won.
#[test]
fn report_has_search_space_controls_and_an_honest_verdict() {
    let dir = folder(true);
    let d = dir.path();
    let text = read(d, "report.txt");
    let html = read(d, "report.html");
    for doc in [&text, &html] {
        assert!(
            doc.contains("Search space (bounds in the tuning scale"),
            "{doc}"
        );
        for needle in [
            "natural lower",
            "natural upper",
            "transform",
            "10^x",
            "1-10^x",
        ] {
            assert!(doc.contains(needle), "search space lacks {needle}");
        }
        assert!(doc.contains("Controls"), "controls missing");
        assert!(doc.contains("fun_evals 12"), "controls missing fun_evals");
        assert!(
            !doc.contains("Table 11."),
            "no book table numbers in titles"
        );
    }
    // The search space row of gamma: tuning bounds and their natural images.
    let line = text
        .lines()
        .find(|l| l.contains("gamma") && l.contains("1-10^x"))
        .expect("gamma row");
    assert!(line.contains("0.99"), "{line}");
    // The tuned configuration won here: the green box.
    assert!(
        html.contains("class=\"statement better\""),
        "verdict colour"
    );

    // Swap the arms' values: the tuned configuration now loses, and the box is not green.
    let journal = d.join("journal.jsonl");
    let text = std::fs::read_to_string(&journal).expect("journal");
    let mut recs: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("json"))
        .collect();
    let val: Vec<usize> = (0..recs.len())
        .filter(|&i| recs[i]["phase"] == "validate")
        .collect();
    for pair in val.chunks(2) {
        if let [a, b] = pair {
            let ya = recs[*a]["y"].clone();
            recs[*a]["y"] = recs[*b]["y"].clone();
            recs[*b]["y"] = ya;
        }
    }
    let lines: Vec<String> = recs.iter().map(std::string::ToString::to_string).collect();
    std::fs::write(&journal, lines.join("\n") + "\n").expect("write");
    write_all(d).expect("report");
    let html = read(d, "report.html");
    assert!(
        html.contains("class=\"statement worse\""),
        "tuned lost: red box"
    );
    assert!(!html.contains("class=\"statement better\""));

    // Every pair differing by the same amount (s_d = 0): a sentence instead of a sample size.
    for pair in val.chunks(2) {
        if let [a, b] = pair {
            recs[*a]["y"] = serde_json::json!(1.0);
            recs[*b]["y"] = serde_json::json!(3.0);
        }
    }
    let lines: Vec<String> = recs.iter().map(std::string::ToString::to_string).collect();
    std::fs::write(&journal, lines.join("\n") + "\n").expect("write");
    write_all(d).expect("report");
    let text = read(d, "report.txt");
    assert!(text.contains("s_d = 0"), "{text}");
    assert!(
        text.contains("power and sample size are not defined"),
        "{text}"
    );
    assert!(!text.contains("0 per configuration"), "{text}");
    let severity = read(d, "plots/severity.svg");
    assert_eq!(
        count(&severity, "Severity analysis"),
        1,
        "one title in the degenerate severity plot"
    );
}

/// The numbers of an SVG attribute list that are coordinates: x, y, cx, cy, x1 … y2, and
/// every number of `points`.
fn coordinates(svg: &str) -> Vec<f64> {
    let mut out = Vec::new();
    for attr in [
        " x=\"",
        " y=\"",
        " cx=\"",
        " cy=\"",
        " x1=\"",
        " y1=\"",
        " x2=\"",
        " y2=\"",
        " points=\"",
    ] {
        for part in svg.split(attr).skip(1) {
            let value = &part[..part.find('"').expect("closing quote")];
            out.extend(
                value
                    .split([' ', ','])
                    .filter_map(|v| v.parse::<f64>().ok()),
            );
        }
    }
    out
}

/// (display width, drawing width) of an SVG: its `width` and its `viewBox` width.
fn scales(svg: &str) -> (f64, f64) {
    let head = &svg[..svg.find('>').expect("svg tag")];
    let attr = |name: &str| -> String {
        let start = head.find(&format!(" {name}=\"")).expect(name) + name.len() + 3;
        head[start..start + head[start..].find('"').expect("quote")].to_string()
    };
    let width: f64 = attr("width").parse().expect("width");
    let view: Vec<f64> = attr("viewBox")
        .split(' ')
        .map(|v| v.parse().expect("viewBox number"))
        .collect();
    (width, view[2])
}

/// plotters rounds to whole pixels; the plots are drawn larger than shown, so curves and the
/// edges of fills fall between the display's pixels (no stair steps, no striped fills), and
/// no line is thinner than one display pixel.
#[test]
fn plots_are_drawn_on_sub_pixels() {
    let dir = folder(true);
    for name in [
        "progress",
        "validation_boxplot",
        "parallel_coordinates",
        "severity",
    ] {
        let svg = read(dir.path(), &format!("plots/{name}.svg"));
        let (shown, drawn) = scales(&svg);
        let scale = drawn / shown;
        assert!(scale >= 2.0, "{name}: drawn at {scale}× the display size");
        let coords = coordinates(&svg);
        let between = coords
            .iter()
            .filter(|v| (*v / scale).fract() != 0.0)
            .count();
        assert!(
            coords.len() > 50 && between * 4 > coords.len(),
            "{name}: {between} of {} coordinates between display pixels",
            coords.len()
        );
        for element in svg.split('<').filter(|e| e.contains("stroke=\"#")) {
            let Some((_, rest)) = element.split_once("stroke-width=\"") else {
                panic!("{name}: a line of the default width (one drawing unit): <{element}");
            };
            let w: f64 = rest[..rest.find('"').expect("quote")]
                .parse()
                .expect("stroke width");
            assert!(w >= scale, "{name}: a line {w} units wide in <{element}");
        }
    }
}

/// A log axis over less than a decade (10^x for x in [-0.6, 0], i.e. 0.25 … 1) gets at least
/// three labelled ticks, not just 1.
#[test]
fn short_log_axes_are_labelled() {
    let mut plan = run_folder::plan(false);
    plan.dimensions[1].lower = -0.6;
    plan.dimensions[1].upper = 0.0;
    if let Some(d) = plan.dimensions[1].default.as_mut() {
        d.tuning = -0.3;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    run_folder::write(dir.path(), &plan, &run_folder::tune_records(&plan));
    write_all(dir.path()).expect("report");
    let svg = read(dir.path(), "plots/parallel_coordinates.svg");
    let labels: Vec<&str> = ["0.3", "0.4", "0.5", "0.6", "0.7", "0.8", "0.9", "1"]
        .into_iter()
        .filter(|l| has_text(&svg, l))
        .collect();
    assert!(labels.len() >= 3, "labelled: {labels:?}");
}
