//! `control.warm_start` against the files: what `spotlang check` reports about each source
//! and what `spotlang run` copies into a new run folder (docs/engine.md, "Warm start").

use crate::diagnostic::{self as d, Diag};
use crate::engine::run_dir;
use crate::engine::warm_start::{self, Issue, Mapped, Used, WARM_FILE};
use crate::plan::Plan;
use crate::syntax::{Format, Node, NodeKind, Span};
use crate::value::Value;
use std::path::Path;

/// Every source of a plan's warm start, read and mapped.
#[derive(Debug, Clone, Default)]
pub struct Resolved {
    pub diags: Vec<Diag>,
    /// (source as the spec writes it, sha256 of its journal, its tuning evaluations, those used).
    pub sources: Vec<(String, String, usize, Vec<Mapped>)>,
}

impl Resolved {
    pub fn has_errors(&self) -> bool {
        self.diags.iter().any(Diag::is_error)
    }

    /// One line per source: how many of its evaluations the run will start from.
    pub fn summary_lines(&self) -> Vec<String> {
        self.sources
            .iter()
            .map(|(s, _, total, used)| {
                format!(
                    "warm start {}: {} of {total} evaluations used",
                    d::sanitize(s),
                    used.len()
                )
            })
            .collect()
    }
}

/// The spans of the `warm_start` entries in the spec text (the key's where an entry has
/// none), in order.
fn spans(format: Option<Format>, src: &str, n: usize) -> Vec<Span> {
    let doc = format.and_then(|f| crate::syntax::parse(src, f).0);
    let control = doc
        .as_ref()
        .and_then(|doc| doc.root.get("control"))
        .and_then(Node::as_table);
    let key = control
        .and_then(|t| t.entry("warm_start"))
        .map_or_else(Span::default, |e| e.key_span);
    let items: Vec<Span> = match control.and_then(|t| t.get("warm_start")).map(|n| &n.kind) {
        Some(NodeKind::Array(items)) => items.iter().map(|i| i.span).collect(),
        _ => Vec::new(),
    };
    (0..n)
        .map(|i| items.get(i).copied().unwrap_or(key))
        .collect()
}

fn show(v: &Value) -> String {
    match v {
        Value::Num(x) => crate::engine::progress::short(*x),
        other => other.to_string(),
    }
}

fn show_opt(v: Option<&Value>) -> String {
    v.map_or("not fixed".to_string(), show)
}

/// Reads and maps every source of `plan.control.warm_start` (paths relative to `spec_dir`),
/// with a diagnostic for each problem, labelled at the source's entry in the spec text `src`.
pub fn resolve(plan: &Plan, spec_dir: &Path, src: &str, format: Option<Format>) -> Resolved {
    let list = &plan.control.warm_start;
    let mut out = Resolved::default();
    if list.is_empty() {
        return out;
    }
    let spans = spans(format, src, list.len());
    let new_names: Vec<&str> = plan.dimensions.iter().map(|d| d.name.as_str()).collect();
    for (source, span) in list.iter().zip(spans) {
        let loaded = match warm_start::load(&spec_dir.join(source)) {
            Ok(s) => s,
            Err(why) => {
                out.diags.push(d::warm_unreadable(span, source, &why));
                continue;
            }
        };
        let (used, issues) = warm_start::map(&loaded, plan);
        for issue in &issues {
            out.diags.push(match issue {
                Issue::ObjectiveDiffers { old, new } => d::warm_objective(span, source, old, new),
                Issue::NoPlan => d::warm_no_plan(span, source),
                Issue::OldVariableGone { name } => {
                    d::warm_variable_gone(span, source, name, &new_names)
                }
                Issue::OldVariableFixed {
                    name,
                    value,
                    dropped,
                } => d::warm_variable_fixed(span, source, name, &show(value), *dropped),
                Issue::NewVariableMissing {
                    name,
                    default: None,
                } => d::warm_variable_missing(span, source, name),
                Issue::NewVariableMissing {
                    name,
                    default: Some(v),
                } => d::warm_variable_default(span, source, name, &show(v)),
                Issue::OutsideBounds {
                    name,
                    lower,
                    upper,
                    dropped,
                } => d::warm_outside_bounds(
                    span,
                    source,
                    name,
                    (&show(lower), &show(upper)),
                    *dropped,
                ),
                Issue::LevelRemoved {
                    name,
                    level,
                    dropped,
                } => d::warm_level_removed(span, source, name, level, *dropped),
                Issue::FixedDiffers { name, old, new } => d::warm_fixed_differs(
                    span,
                    source,
                    name,
                    &show_opt(old.as_ref()),
                    &show_opt(new.as_ref()),
                ),
            });
        }
        let total = loaded
            .records
            .iter()
            .filter(|r| r.phase == crate::journal::Phase::Tune)
            .count();
        if used.is_empty() && !issues.iter().any(Issue::is_error) {
            out.diags.push(d::warm_nothing_used(span, source, total));
        }
        out.sources
            .push((source.clone(), loaded.fingerprint, total, used));
    }
    out
}

/// The rendered diagnostics of a plan's warm start, `None` when there are none.
pub fn render(resolved: &Resolved, name: &str, src: &str) -> Option<String> {
    if resolved.diags.is_empty() {
        return None;
    }
    Some(d::render(
        &resolved.diags,
        name,
        src,
        crate::frontend::color(),
    ))
}

/// Whether the run folder `dir` still needs its warm start written: it has no `warm.json`
/// and its journal holds nothing yet.
pub fn pending(dir: &Path) -> bool {
    !dir.join(WARM_FILE).exists()
        && std::fs::metadata(dir.join(run_dir::JOURNAL_FILE)).map_or(true, |m| m.len() == 0)
}

/// Copies the evaluations of `resolved` into the (new) run folder's journal as phase `warm`,
/// then writes `warm.json`, the mark that this was done.
pub fn write(dir: &Path, resolved: &Resolved) -> Result<usize, String> {
    let named: Vec<(String, Vec<Mapped>)> = resolved
        .sources
        .iter()
        .map(|(s, _, _, m)| (s.clone(), m.clone()))
        .collect();
    let records = warm_start::records(&named);
    let path = dir.join(run_dir::JOURNAL_FILE);
    // The new journal whole, through a rename: a kill leaves all of the warm start or none.
    let mut text = String::new();
    for r in &records {
        text.push_str(&serde_json::to_string(r).map_err(|e| e.to_string())?);
        text.push('\n');
    }
    run_dir::write_file(&path, text.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))?;
    let used: Vec<Used> = resolved
        .sources
        .iter()
        .map(|(s, sha, total, m)| Used {
            source: s.clone(),
            sha256: sha.clone(),
            evaluations: *total,
            used: m.len(),
        })
        .collect();
    let json = serde_json::to_string_pretty(&used).expect("warm.json always serializes");
    let p = dir.join(WARM_FILE);
    run_dir::write_file(&p, (json + "\n").as_bytes())
        .map_err(|e| format!("{}: {e}", p.display()))?;
    Ok(records.len())
}
