//! The sizes a spec may ask for: what runs on one machine in reasonable memory. A spec beyond
//! them is refused with a `spotlang::limit::exceeded` diagnostic before anything is allocated,
//! instead of aborting on allocation, overflowing the stack or turning bounds into infinities
//! later. `spotlang explain spotlang::limit::exceeded` lists them; a unit test keeps that text
//! and these constants in step.

use super::Cx;
use crate::check::CheckedSpec;
use crate::diagnostic as d;
use crate::plan::VarType;
use crate::syntax::{Node, Span, Table};
use crate::value::Value;

/// Tuned variables.
pub const MAX_DIMENSIONS: usize = 1_000;
/// Levels of one factor.
pub const MAX_LEVELS: usize = 10_000;
/// Evaluations of a run (`control.fun_evals`): the Kriging model holds an n × n matrix.
pub const MAX_FUN_EVALS: usize = 20_000;
/// Evaluations per new point (`control.replicates`), points per iteration (`control.batch`)
/// and validation replicates per configuration.
pub const MAX_REPEATS: usize = 10_000;
/// Population of the surrogate search (differential evolution).
pub const MAX_POPULATION: usize = 100_000;
/// Largest magnitude of a bound in the tuning scale: squared distances stay finite.
pub const MAX_BOUND: f64 = 1e150;
/// Longest command timeout, in seconds (about 31 years).
pub const MAX_TIMEOUT: f64 = 1e9;
/// Operators in one expression, and nesting depth of its parentheses and calls: defined with
/// the expression language, which the parser checks before it builds a tree.
pub use crate::expr::{MAX_EXPR_NESTING, MAX_EXPR_OPERATORS};

/// The node at `path` below `root`.
fn node_at<'a>(root: &'a Table, path: &[&str]) -> Option<&'a Node> {
    let (last, init) = path.split_last()?;
    let mut t = root;
    for k in init {
        t = t.get(k)?.as_table()?;
    }
    t.get(last)
}

/// The span of the key at `path`, else of the nearest table above it that exists.
fn span_at(root: &Table, path: &[&str], whole: Span) -> Span {
    (1..=path.len())
        .rev()
        .find_map(|n| node_at(root, &path[..n]).map(|node| node.span))
        .unwrap_or(whole)
}

/// Checks the number of tuned variables before they are looked at one by one.
pub(super) fn dimensions(cx: &mut Cx, root: &Table, whole: Span) -> bool {
    let n = root
        .get("tunevars")
        .and_then(Node::as_table)
        .map_or(0, |t| t.entries.len());
    if n > MAX_DIMENSIONS {
        let span = root.entry("tunevars").map_or(whole, |e| e.key_span);
        cx.push(d::limit_exceeded(
            "tuned variables",
            n as f64,
            &format!("at most {MAX_DIMENSIONS}"),
            span,
        ));
        return false;
    }
    true
}

/// Checks the sizes of a spec that passed every other check.
pub(super) fn spec(cx: &mut Cx, root: &Table, whole: Span, spec: &CheckedSpec) {
    let c = &spec.control;
    let over = |cx: &mut Cx, what: &str, value: f64, limit: String, path: &[&str]| {
        cx.push(d::limit_exceeded(
            what,
            value,
            &limit,
            span_at(root, path, whole),
        ));
    };
    if c.fun_evals > MAX_FUN_EVALS {
        over(
            cx,
            "control.fun_evals",
            c.fun_evals as f64,
            format!("at most {MAX_FUN_EVALS}"),
            &["control", "fun_evals"],
        );
    }
    for (what, v, path) in [
        (
            "control.replicates",
            c.replicates,
            &["control", "replicates"][..],
        ),
        ("control.batch", c.batch, &["control", "batch"][..]),
        (
            "control.design.replicates",
            c.design.replicates,
            &["control", "design", "replicates"][..],
        ),
        (
            "validation.replicates",
            spec.validation.as_ref().map_or(0, |v| v.replicates),
            &["validation", "replicates"][..],
        ),
    ] {
        if v > MAX_REPEATS {
            over(cx, what, v as f64, format!("at most {MAX_REPEATS}"), path);
        }
    }
    if c.design.size > MAX_FUN_EVALS {
        over(
            cx,
            "control.design.size",
            c.design.size as f64,
            format!("at most {MAX_FUN_EVALS}"),
            &["control", "design", "size"],
        );
    }
    if c.optimizer.population > MAX_POPULATION {
        over(
            cx,
            "control.optimizer.population",
            c.optimizer.population as f64,
            format!("at most {MAX_POPULATION}"),
            &["control", "optimizer", "population"],
        );
    }
    if let Some(cmd) = &spec.experiment.command
        && let Some(t) = cmd.timeout
        && t > MAX_TIMEOUT
    {
        over(
            cx,
            "timeout",
            t,
            format!("at most {MAX_TIMEOUT:e} seconds"),
            &["objective", "timeout"],
        );
    }
    for dim in &spec.dimensions {
        let var = |key: &'static str| ["tunevars", dim.name.as_str(), key];
        if dim.var_type == VarType::Factor {
            if dim.levels.len() > MAX_LEVELS {
                over(
                    cx,
                    &format!("levels of `{}`", dim.name),
                    dim.levels.len() as f64,
                    format!("at most {MAX_LEVELS}"),
                    &var("levels"),
                );
            }
            continue;
        }
        for (key, v, natural) in [
            ("lower", dim.lower, dim.natural_lower),
            ("upper", dim.upper, dim.natural_upper),
        ] {
            if v.abs() > MAX_BOUND {
                over(
                    cx,
                    &format!("{key} bound of `{}`", dim.name),
                    v,
                    format!("[-{MAX_BOUND:e}, {MAX_BOUND:e}]"),
                    &var(key),
                );
            } else if !natural.is_finite() {
                over(
                    cx,
                    &format!("{key} bound of `{}` in the natural scale", dim.name),
                    natural,
                    "the finite numbers".into(),
                    &var(key),
                );
            }
        }
    }
    // Text that reaches terminals, reports and spreadsheets: no control characters.
    let mut texts: Vec<(String, &str, Vec<&str>)> = vec![(
        "experiment name".into(),
        spec.experiment.name.as_str(),
        vec!["experiment", "name"],
    )];
    for dim in &spec.dimensions {
        for l in &dim.levels {
            if let Value::Str(s) = l {
                texts.push((
                    format!("a level of `{}`", dim.name),
                    s,
                    vec!["tunevars", dim.name.as_str(), "levels"],
                ));
            }
        }
    }
    for (k, v) in &spec.fixed {
        if let Value::Str(s) = v {
            texts.push((format!("fixed `{k}`"), s, vec!["fixvars", k.as_str()]));
        }
    }
    for (what, text, path) in texts {
        if text
            .chars()
            .any(|c| d::sanitize(&c.to_string()) != c.to_string())
        {
            cx.push(d::control_character(
                &what,
                text,
                span_at(root, &path, whole),
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnostic::Code;

    #[test]
    fn explain_lists_every_limit() {
        let text = Code::LimitExceeded.explain();
        for n in [
            "1,000", "10,000", "20,000", "100,000", "1e150", "1e9", "256", "32",
        ] {
            assert!(text.contains(n), "explain lacks {n}");
        }
        assert_eq!(
            (
                MAX_DIMENSIONS,
                MAX_LEVELS,
                MAX_FUN_EVALS,
                MAX_REPEATS,
                MAX_POPULATION
            ),
            (1_000, 10_000, 20_000, 10_000, 100_000)
        );
        assert_eq!((MAX_BOUND, MAX_TIMEOUT), (1e150, 1e9));
        assert_eq!((MAX_EXPR_OPERATORS, MAX_EXPR_NESTING), (256, 32));
    }
}
