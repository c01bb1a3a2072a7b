//! `spotlang plan --diff A B [--format text|json]`: the differences between two specs'
//! compiled plans, key by key: variables, bounds in both scales, controls, budget,
//! validation. The lines are those a rerun into a run folder of A with spec B is refused
//! with (`engine::run_dir::plan_differences`); `control.jobs` and the executor, which
//! change no result, are left out as there.

use crate::engine::run_dir::{Difference, plan_differences, plan_json};
use crate::frontend::load;
use std::path::PathBuf;
use std::process::ExitCode;

/// Exit 0 when the plans are the same, 1 when they differ (as `diff(1)`), 2 when a spec
/// cannot be read and 1 when it has errors.
pub fn run(pair: &[PathBuf], json: bool) -> ExitCode {
    let [a, b] = pair else {
        eprintln!("spotlang plan --diff: two spec files are needed");
        return ExitCode::from(super::EXIT_USAGE);
    };
    let mut plans = Vec::with_capacity(2);
    for file in [a, b] {
        match load(file) {
            Ok(l) => {
                eprint!("{}", l.warnings);
                plans.push(l.plan);
            }
            Err(f) => {
                eprint!("{}", f.rendered);
                return ExitCode::from(if f.io {
                    super::EXIT_USAGE
                } else {
                    super::EXIT_ERRORS
                });
            }
        }
    }
    let diffs = plan_differences(plan_json(&plans[0]), plan_json(&plans[1]));
    if json {
        println!(
            "{}",
            to_json(&a.display().to_string(), &b.display().to_string(), &diffs)
        );
    } else {
        print!(
            "{}",
            to_text(&a.display().to_string(), &b.display().to_string(), &diffs)
        );
    }
    ExitCode::from(if diffs.is_empty() {
        super::EXIT_OK
    } else {
        super::EXIT_ERRORS
    })
}

/// One line per difference, `key: A's value → B's value`, the user's keys first.
pub fn to_text(a: &str, b: &str, diffs: &[Difference]) -> String {
    if diffs.is_empty() {
        return format!("{a} and {b} compile to the same plan\n");
    }
    let mut out = format!(
        "{} difference{} ({a} → {b}):\n",
        diffs.len(),
        if diffs.len() == 1 { "" } else { "s" }
    );
    for d in diffs {
        out.push_str(&format!("  - {d}\n"));
    }
    out
}

/// `{"a", "b", "same", "differences": [{"key", "a", "b", "derived", "line"}]}`; an absent
/// value is `null`.
pub fn to_json(a: &str, b: &str, diffs: &[Difference]) -> String {
    let items: Vec<serde_json::Value> = diffs
        .iter()
        .map(|d| {
            serde_json::json!({
                "key": d.key,
                "a": d.old,
                "b": d.new,
                "derived": d.derived,
                "line": d.to_string(),
            })
        })
        .collect();
    let v = serde_json::json!({
        "a": a,
        "b": b,
        "same": diffs.is_empty(),
        "differences": items,
    });
    serde_json::to_string_pretty(&v).expect("JSON values always serialize")
}
