//! The plan a spec would compile to under another budget: how a rerun into a run folder
//! tells "only `fun_evals` or `max_time` changed" (a continuation) from any other change.
//!
//! Under the `default` profile some controls the spec leaves unset follow the budget (the
//! initial design size, `model.exploit_last`), so comparing plans key by key would call a
//! raise a change of those too. Instead the spec is compiled once more with the run folder's
//! budget put in its `[control]` table; if that plan equals the folder's, the budget is all
//! that differs.

use crate::plan::Plan;
use crate::syntax::{Doc, Entry, Format, Node, NodeKind, Span, Table};

/// `src` compiled with `control.fun_evals = fun_evals` and `control.max_time = max_time`
/// (`None`: the key removed); `None` when it does not compile.
pub fn with_limits(
    src: &str,
    format: Format,
    fun_evals: usize,
    max_time: Option<f64>,
) -> Option<Plan> {
    let (doc, diags) = crate::syntax::parse(src, format);
    let mut doc: Doc = doc?;
    if diags.iter().any(crate::diagnostic::Diag::is_error) {
        return None;
    }
    if doc.root.get("control").is_none() {
        doc.root
            .entries
            .push(entry("control", NodeKind::Table(Table::default())));
    }
    let Some(NodeKind::Table(control)) = doc.root.entry_mut("control").map(|e| &mut e.value.kind)
    else {
        return None;
    };
    set(
        control,
        "fun_evals",
        Some(NodeKind::Int(i64::try_from(fun_evals).ok()?)),
    );
    set(control, "max_time", max_time.map(NodeKind::Float));
    let (checked, _) = crate::check::check(&doc, src);
    checked.map(super::compile)
}

fn entry(key: &str, kind: NodeKind) -> Entry {
    Entry {
        key: key.to_string(),
        key_span: Span::default(),
        value: Node::new(kind, Span::default()),
        comments: Vec::new(),
        trailing: None,
        closing: None,
    }
}

fn set(t: &mut Table, key: &str, kind: Option<NodeKind>) {
    match (t.entry_mut(key), kind) {
        (Some(e), Some(k)) => e.value.kind = k,
        (None, Some(k)) => t.entries.push(entry(key, k)),
        (Some(_), None) => t.entries.retain(|e| e.key != key),
        (None, None) => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: &str = r#"
[experiment]
name = "b"
objective = "branin"

[tunevars]
x1 = { type = "numeric", lower = -5, upper = 10 }
x2 = { type = "numeric", lower = 0, upper = 15 }

[control]
fun_evals = 60
"#;

    #[test]
    fn recompiles_with_the_old_budget() {
        let Some(old) = with_limits(SPEC, Format::Toml, 30, Some(2.0)) else {
            panic!("the spec compiles")
        };
        assert_eq!(old.control.fun_evals, 30);
        assert_eq!(old.control.max_time, Some(2.0));
        // Under the default profile the design size follows the budget (at most half of it).
        let Ok(direct) =
            super::super::load_str("s", &SPEC.replace("60", "30"), Format::Toml, false)
        else {
            panic!("the spec compiles")
        };
        assert_eq!(old.control.design, direct.plan.control.design);
        assert_eq!(old.control.model, direct.plan.control.model);
        let back = with_limits(SPEC, Format::Toml, 60, None).map(|p| p.control.max_time);
        assert_eq!(back, Some(None));
    }
}
