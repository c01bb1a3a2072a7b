//! `results.csv`: one row per evaluation (tuning and validation), one column per variable in
//! the natural scale, for pandas (`pd.read_csv`) and R (`read.csv`).
//!
//! A failed evaluation has an empty `y` (NA in R, NaN in pandas) and its reason in `error`;
//! it is never written as a number.
//!
//! Text cells (factor levels, names, failure reasons) that a spreadsheet would run as a
//! formula, those starting with `=`, `+`, `-`, `@`, a tab or a carriage return, get a leading
//! `'`, the usual guard against CSV formula injection (OWASP, "CSV Injection"). Numbers are
//! never text cells, so a negative value stays a number.

use crate::journal::{Phase, Record, Status};
use crate::plan::Plan;
use crate::value::Value;

fn quote(field: &str) -> String {
    if field.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", field.replace('"', "\"\""))
    } else {
        field.to_string()
    }
}

/// A text cell, guarded against being read as a formula.
fn text(field: &str) -> String {
    if field.starts_with(['=', '+', '-', '@', '\t', '\r']) {
        format!("'{field}")
    } else {
        field.to_string()
    }
}

fn num(v: f64) -> String {
    // Rust's shortest round-trip representation: read back bit for bit.
    format!("{v}")
}

fn value(v: &Value) -> String {
    match v {
        Value::Int(i) => i.to_string(),
        Value::Num(x) => num(*x),
        Value::Str(s) => text(s),
    }
}

/// The CSV text of `records`: columns `phase, eval, iteration, config, seed, status, y,
/// seconds`, then every variable (tuned, fixed, relative, then any other parameter the journal
/// holds), then `error`.
pub fn results_csv(plan: &Plan, records: &[Record]) -> String {
    let mut columns: Vec<String> = plan
        .dimensions
        .iter()
        .map(|d| d.name.clone())
        .chain(plan.fixed.keys().cloned())
        .chain(plan.relative.iter().map(|r| r.name.clone()))
        .collect();
    for r in records {
        for k in r.params.keys() {
            if !columns.contains(k) {
                columns.push(k.clone());
            }
        }
    }
    let fixed_head = [
        "phase",
        "eval",
        "iteration",
        "config",
        "seed",
        "status",
        "y",
        "seconds",
    ];
    let mut out = String::new();
    let head: Vec<String> = fixed_head
        .iter()
        .map(std::string::ToString::to_string)
        .chain(columns.iter().cloned())
        .chain(std::iter::once("error".to_string()))
        .map(|s| quote(&text(&s)))
        .collect();
    out.push_str(&head.join(","));
    out.push('\n');
    for r in records {
        let mut row = vec![
            match r.phase {
                Phase::Tune => "tune".to_string(),
                Phase::Validate => "validate".to_string(),
                Phase::Warm => "warm".to_string(),
            },
            r.eval.to_string(),
            r.iteration.to_string(),
            text(r.config.as_deref().unwrap_or_default()),
            r.seed.to_string(),
            match r.status {
                Status::Ok => "ok".to_string(),
                Status::Failed => "failed".to_string(),
            },
            match (r.status, r.y) {
                (Status::Ok, Some(y)) if y.is_finite() => num(y),
                _ => String::new(),
            },
            num(r.seconds),
        ];
        for c in &columns {
            row.push(r.params.get(c).map(value).unwrap_or_default());
        }
        row.push(text(r.error.as_deref().unwrap_or_default()));
        let row: Vec<String> = row.iter().map(|f| quote(f)).collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}
