//! `report.html`: one self-contained page (inline CSS, the SVG plots inlined, no scripts, no
//! network) with the tuning result and the book's Tables 11.2 and 11.3.

use super::summary::Summary;
use super::tables::{
    TITLE_CONFIGS, TITLE_SPACE, TITLE_STATS, degenerate_note, table_11_2_rows, table_11_3_rows,
};
use crate::analysis::stats::fmt_g;
use crate::value::{Params, Value};

pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn table(rows: &[Vec<String>]) -> String {
    let mut out = String::from("<table>\n");
    for (i, r) in rows.iter().enumerate() {
        let tag = if i == 0 { "th" } else { "td" };
        out.push_str("<tr>");
        for cell in r {
            out.push_str(&format!("<{tag}>{}</{tag}>", escape(cell)));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</table>\n");
    out
}

fn value(v: &Value) -> String {
    match v {
        Value::Num(x) => fmt_g(*x),
        other => other.to_string(),
    }
}

fn params_table(p: &Params) -> String {
    let mut rows = vec![vec!["variable".to_string(), "value".to_string()]];
    rows.extend(p.iter().map(|(k, v)| vec![k.clone(), value(v)]));
    table(&rows)
}

/// Removes an XML declaration, so the SVG can sit inside HTML.
fn inline_svg(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    }
}

const STYLE: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;\
max-width:1150px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
h1{font-size:1.6em}h2{margin-top:1.8em;border-bottom:1px solid #ddd;padding-bottom:.2em}\
table{border-collapse:collapse;margin:.6em 0}td,th{border:1px solid #ccc;padding:.25em .7em;\
text-align:left}th{background:#f3f3f3}tr:nth-child(even) td{background:#fafafa}\
figure{margin:1.2em 0}figcaption{color:#555;font-size:.92em}svg{max-width:100%;height:auto}\
.note{color:#555}.statement{background:#f3f3f3;border-left:4px solid #888;padding:.5em 1em}\
.statement.better{background:#eef6ee;border-left-color:#2ca02c}\
.statement.worse{background:#fbeeee;border-left-color:#d62728}pre{font-size:.9em}";

/// The colour of the verdict box: green only where the test found the tuned configuration
/// better, red where it did worse on average, grey otherwise.
pub fn verdict_class(c: &crate::analysis::stats::Comparison) -> &'static str {
    if c.decision.rejected() && c.mean_diff > 0.0 {
        "better"
    } else if c.mean_diff < 0.0 {
        "worse"
    } else {
        "even"
    }
}

/// The page. `plots` are (file name, caption, SVG text) in display order.
pub fn report_html(s: &Summary, plots: &[(&str, String, String)]) -> String {
    let mut b = String::new();
    b.push_str(&format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n\
         <title>spotlang report: {}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n",
        escape(&s.experiment)
    ));
    b.push_str(&format!(
        "<h1>spotlang report: {}</h1>\n<p>Objective <code>{}</code>; {} of {} tuning \
         evaluations ({} failed), {} configurations, initial design {} evaluations; \
         <code>seed_spot</code> {}, <code>seed_fun</code> {}.</p>\n",
        escape(&s.experiment),
        escape(&s.objective),
        s.evaluations,
        s.budget,
        s.failures,
        s.configurations,
        s.initial_evaluations,
        s.seed_spot,
        s.seed_fun
    ));
    b.push_str(&format!("<h2>{TITLE_SPACE}</h2>\n"));
    b.push_str(&table(&s.search_space));
    if !s.search_space_notes.trim().is_empty() {
        b.push_str(&format!(
            "<pre>{}</pre>\n",
            escape(s.search_space_notes.trim_end())
        ));
    }
    b.push_str("<h2>Tuning result</h2>\n");
    match (&s.best_single, &s.best_x) {
        (Some(best), Some(x)) => {
            b.push_str(&format!(
                "<h3>Best single evaluation (SPOT's xbest)</h3>\n<p>y = {} (evaluation {}, \
                 seed {})</p>\n",
                fmt_g(best.y),
                best.eval,
                best.seed
            ));
            b.push_str(&params_table(x));
        }
        _ => b.push_str("<p class=\"note\">No successful tuning evaluation.</p>\n"),
    }
    if let Some(m) = &s.best_mean {
        b.push_str(&format!(
            "<h3>Best configuration by mean over its replicates</h3>\n<p>mean = {}, sd = {}, \
             n = {}{}</p>\n",
            fmt_g(m.mean),
            m.sd.map_or("–".into(), fmt_g),
            m.n,
            if m.n_failed > 0 {
                format!(", {} failed", m.n_failed)
            } else {
                String::new()
            }
        ));
        b.push_str(&params_table(&m.x));
    }
    match &s.validation {
        None => b.push_str(
            "<h2>Validation</h2>\n<p class=\"note\">The spec has no validation block, so the \
             tuned configuration was not compared with the defaults.</p>\n",
        ),
        Some(v) => {
            b.push_str(&format!(
                "<h2>Validation</h2>\n<p>{} replicates each of the tuned and the default \
                 configuration, seeds {}…{}, replicate i of both with the same seed (common \
                 random numbers){}.{}</p>\n",
                v.replicates,
                v.seed_start,
                v.seed_start + v.replicates.saturating_sub(1) as u64,
                if v.fixed.is_empty() {
                    String::new()
                } else {
                    format!(
                        ", with {}",
                        escape(
                            &v.fixed
                                .iter()
                                .map(|(k, x)| format!("{k} = {}", value(x)))
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    )
                },
                if v.complete {
                    ""
                } else {
                    " <strong>The validation is incomplete.</strong>"
                }
            ));
            b.push_str(&format!("<h3>{TITLE_CONFIGS}</h3>\n"));
            b.push_str(&table(&table_11_2_rows(v)));
            b.push_str(&format!("<h3>{TITLE_STATS}</h3>\n"));
            match (table_11_3_rows(v), &v.table_11_3) {
                (Some(rows), Some(t)) => {
                    b.push_str(&table(&rows));
                    b.push_str(&format!(
                        "<p class=\"statement {}\">{}</p>\n",
                        verdict_class(&t.comparison),
                        escape(&t.severity_statement)
                    ));
                    if let Some(note) = degenerate_note(v) {
                        b.push_str(&format!("<p class=\"statement\">{}</p>\n", escape(&note)));
                    }
                    b.push_str(
                        "<p class=\"note\">Paired one-sided z test of H0: μ ≤ 0 on \
                         d<sub>i</sub> = default<sub>i</sub> − tuned<sub>i</sub> (smaller is \
                         better, so μ &gt; 0 means the tuned configuration is better).</p>\n",
                    );
                }
                _ => b.push_str(&format!(
                    "<p class=\"note\">{}</p>\n",
                    escape(v.note.as_deref().unwrap_or("not available"))
                )),
            }
        }
    }
    b.push_str("<h2>Plots</h2>\n");
    for (name, caption, svg) in plots {
        b.push_str(&format!(
            "<figure id=\"{}\">\n{}\n<figcaption>{} (<code>plots/{}</code>)</figcaption>\n\
             </figure>\n",
            escape(name.trim_end_matches(".svg")),
            inline_svg(svg),
            escape(caption),
            escape(name)
        ));
    }
    b.push_str(&format!(
        "<h2>Controls</h2>\n<p class=\"note\">SPOT's defaults filled in.</p>\n<pre>{}</pre>\n",
        escape(s.controls.trim_end())
    ));
    if !s.deviations.is_empty() {
        b.push_str("<h2>Deviations from R's SPOT</h2>\n<ul>\n");
        for d in &s.deviations {
            b.push_str(&format!("<li>{}</li>\n", escape(d)));
        }
        b.push_str("</ul>\n");
    }
    b.push_str("</body>\n</html>\n");
    b
}
