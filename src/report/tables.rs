//! The text report (`report.txt`, also what `spotlang run` prints at the end): the search
//! space (laid out as the book's Table 11.1), the tuning result, default vs. tuned (as the
//! book's Table 11.2), the statistics (as its Table 11.3), the controls and the deviations.

use super::summary::{Summary, ValidationSummary};
use crate::analysis::stats::{fmt_g, fmt_p};
use crate::value::{Params, Value};

fn fmt_value(v: &Value) -> String {
    match v {
        Value::Num(x) => fmt_g(*x),
        other => other.to_string(),
    }
}

fn params_line(p: &Params) -> String {
    p.iter()
        .map(|(k, v)| format!("{k} = {}", fmt_value(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "–".to_string(), fmt_g)
}

/// The width in characters of each column of a text table: the widest cell of the column.
pub fn column_widths(rows: &[Vec<String>]) -> Vec<usize> {
    let ncol = rows.iter().map(Vec::len).max().unwrap_or(0);
    (0..ncol)
        .map(|c| {
            rows.iter()
                .filter_map(|r| r.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect()
}

/// Left-aligned columns separated by two spaces, with a rule under the header.
pub fn columns(rows: &[Vec<String>]) -> String {
    let widths = column_widths(rows);
    let ncol = widths.len();
    let mut out = String::new();
    for (i, r) in rows.iter().enumerate() {
        let line: Vec<String> = r
            .iter()
            .enumerate()
            .map(|(c, s)| format!("{s}{}", " ".repeat(widths[c] - s.chars().count())))
            .collect();
        out.push_str("  ");
        out.push_str(line.join("  ").trim_end());
        out.push('\n');
        if i == 0 {
            let total: usize = widths.iter().sum::<usize>() + 2 * ncol.saturating_sub(1);
            out.push_str(&format!("  {}\n", "─".repeat(total)));
        }
    }
    out
}

/// Table 11.2 rows: header, one row per variable, then mean and sd of the validation results.
pub fn table_11_2_rows(v: &ValidationSummary) -> Vec<Vec<String>> {
    let t = &v.table_11_2;
    let mut rows = vec![vec![
        "variable".to_string(),
        "type".to_string(),
        "transform".to_string(),
        "default".to_string(),
        "tuned".to_string(),
    ]];
    for r in &t.rows {
        rows.push(vec![
            r.variable.clone(),
            r.var_type.clone(),
            r.transform.clone(),
            r.default.as_ref().map_or("–".into(), fmt_value),
            fmt_value(&r.tuned),
        ]);
    }
    let blank = || vec![String::new(), String::new()];
    let mut mean = vec!["validation mean".to_string()];
    mean.extend(blank());
    mean.push(opt(t.default.mean));
    mean.push(opt(t.tuned.mean));
    let mut sd = vec!["validation sd".to_string()];
    sd.extend(blank());
    sd.push(opt(t.default.sd));
    sd.push(opt(t.tuned.sd));
    let mut n = vec!["successful runs".to_string()];
    n.extend(blank());
    n.push(format!("{} (failed {})", t.default.n, t.default.failed));
    n.push(format!("{} (failed {})", t.tuned.n, t.tuned.failed));
    rows.extend([mean, sd, n]);
    rows
}

/// Titles of the validation tables, the same in every experiment's report.
pub const TITLE_CONFIGS: &str = "Default and tuned configuration";
pub const TITLE_STATS: &str = "Default (baseline) vs. tuned (candidate), paired z test";
pub const TITLE_SPACE: &str = "Search space (bounds in the tuning scale, then the natural scale)";

/// A sentence for a validation whose differences do not vary (s_d = 0: every pair differs
/// by the same amount, e.g. a noise-free objective), where power and sample size say nothing.
pub fn degenerate_note(v: &ValidationSummary) -> Option<String> {
    let c = &v.table_11_3.as_ref()?.comparison;
    (c.sd_diff == 0.0).then(|| {
        format!(
            "Every pair differs by the same amount (s_d = 0; default − tuned = {} on every seed), \
             so there is no noise to test against: the test's cut-off is 0, and power and sample \
             size are not defined. The tuned configuration is {} on every validation seed.",
            fmt_g(c.mean_diff),
            if c.mean_diff > 0.0 {
                "better"
            } else if c.mean_diff < 0.0 {
                "worse"
            } else {
                "as good as the default"
            }
        )
    })
}

/// Table 11.3 rows: statistic and value.
pub fn table_11_3_rows(v: &ValidationSummary) -> Option<Vec<Vec<String>>> {
    let t = v.table_11_3.as_ref()?;
    let c = &t.comparison;
    let degenerate = c.sd_diff == 0.0;
    let row = |k: &str, v: String| vec![k.to_string(), v];
    Some(vec![
        row("statistic", "value".to_string()),
        row("pairs n", fmt_g(c.n)),
        row("mean difference x̄ (default − tuned)", fmt_g(c.mean_diff)),
        row("sd of differences s_d", fmt_g(c.sd_diff)),
        row("cut-off c = z₁₋α·s_d/√n", fmt_g(c.cutoff)),
        row("p-value (H0: μ ≤ 0)", fmt_p(c.p_value)),
        row(
            "decision",
            format!("{} at α = {}", c.decision.label(), fmt_g(c.alpha)),
        ),
        row(
            "power at Δ",
            match (c.delta, c.power) {
                (Some(d), Some(p)) => format!("{} (Δ = {})", fmt_g(p), fmt_g(d)),
                _ => "–".to_string(),
            },
        ),
        row("Cohen's d", opt(c.cohens_d)),
        row("Hedges' g", opt(c.hedges_g)),
        row("severity at Δ", opt(c.severity)),
        row(
            &format!("sample size for β = {}", fmt_g(c.beta)),
            match c.sample_size {
                _ if degenerate => "– (s_d = 0)".to_string(),
                Some(n) => format!("{} per configuration", n.ceil()),
                None => "–".to_string(),
            },
        ),
    ])
}

/// The whole text report.
pub fn report_text(s: &Summary) -> String {
    let mut out = format!(
        "spotlang report: {} (objective {})\n\n",
        s.experiment, s.objective
    );
    out.push_str(&format!("{TITLE_SPACE}\n"));
    out.push_str(&columns(&s.search_space));
    out.push_str(&s.search_space_notes);
    out.push('\n');
    out.push_str(&format!(
        "Tuning: {} of {} evaluations ({} failed), {} configurations, initial design {} \
         evaluations; seed_spot {}, seed_fun {}\n",
        s.evaluations,
        s.budget,
        s.failures,
        s.configurations,
        s.initial_evaluations,
        s.seed_spot,
        s.seed_fun
    ));
    if s.warm_start_evaluations > 0 {
        out.push_str(&format!(
            "Warm start: {} evaluations of earlier runs (control.warm_start) informed the model and took the place of as many initial design points; \
             they are not counted above, and the best below is this run's own\n",
            s.warm_start_evaluations
        ));
    }
    for r in &s.budget_raises {
        out.push_str(&format!(
            "Budget raised {} after {} evaluations: {} → {}\n",
            r.time,
            r.at_evaluations,
            r.from.describe(),
            r.to.describe()
        ));
    }
    match (&s.best_single, &s.best_x) {
        (Some(b), Some(x)) => out.push_str(&format!(
            "Best single evaluation: y = {} (evaluation {}, seed {})\n  {}\n",
            fmt_g(b.y),
            b.eval,
            b.seed,
            params_line(x)
        )),
        _ => out.push_str("Best single evaluation: none (no successful evaluation)\n"),
    }
    if let Some(b) = &s.best_mean {
        out.push_str(&format!(
            "Best configuration by mean: mean = {}, sd = {}, n = {}{}\n  {}\n",
            fmt_g(b.mean),
            opt(b.sd),
            b.n,
            if b.n_failed > 0 {
                format!(" ({} failed)", b.n_failed)
            } else {
                String::new()
            },
            params_line(&b.x)
        ));
    }
    match &s.validation {
        None => out.push_str("\nNo validation block: no comparison with the defaults.\n"),
        Some(v) => {
            let overrides: Params = v.fixed.clone();
            out.push_str(&format!(
                "\nValidation: {} replicates each of the tuned and the default configuration, \
                 seeds {}…{} (paired){}{}\n",
                v.replicates,
                v.seed_start,
                v.seed_start + v.replicates.saturating_sub(1) as u64,
                if overrides.is_empty() {
                    String::new()
                } else {
                    format!(", with {}", params_line(&overrides))
                },
                if v.complete { "" } else { " — INCOMPLETE" }
            ));
            out.push_str(&format!("\n{TITLE_CONFIGS}\n"));
            out.push_str(&columns(&table_11_2_rows(v)));
            match table_11_3_rows(v) {
                Some(rows) => {
                    out.push_str(&format!("\n{TITLE_STATS}\n"));
                    out.push_str(&columns(&rows));
                    if let Some(t) = &v.table_11_3 {
                        out.push_str(&format!("  {}\n", t.severity_statement));
                    }
                    if let Some(note) = degenerate_note(v) {
                        out.push_str(&format!("  {note}\n"));
                    }
                }
                None => out.push_str(&format!(
                    "\n{TITLE_STATS}: {}\n",
                    v.note.as_deref().unwrap_or("not available")
                )),
            }
        }
    }
    out.push_str("\nControls (SPOT's defaults filled in):\n");
    out.push_str(&s.controls);
    if !s.deviations.is_empty() {
        out.push_str("\nDeviations from R's SPOT:\n");
        for d in &s.deviations {
            out.push_str(&format!("  - {d}\n"));
        }
    }
    out
}
