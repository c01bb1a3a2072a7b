//! Tuned, fixed and relative variables.

use super::{Cx, keys, objective};
use crate::diagnostic as d;
use crate::expr::{Expr, Func};
use crate::objective::Schema;
use crate::plan::{DefaultValue, Dimension, RelVar, VarType};
use crate::syntax::{Node, NodeKind, Span, Table};
use crate::transform::Transform;
use crate::value::Value;
use indexmap::IndexMap;

/// Tuned variables in declaration order; `None` for one that has errors.
pub(super) fn tuned(
    cx: &mut Cx,
    table: Option<&Table>,
    schema: Option<&Schema>,
) -> Vec<Option<Dimension>> {
    let Some(table) = table else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (index, e) in table.entries.iter().enumerate() {
        if let Some(s) = schema
            && objective::param(s, &e.key).is_none()
        {
            objective::report_unknown(cx, s, &e.key, e.key_span);
        }
        let dim = match &e.value.kind {
            NodeKind::Table(t) => one_tuned(cx, index, &e.key, e.key_span, t, schema),
            _ => {
                cx.push(d::wrong_type(
                    &e.key,
                    e.value.span,
                    "a table",
                    e.value.kind_name(),
                ));
                None
            }
        };
        out.push(dim);
    }
    out
}

fn one_tuned(
    cx: &mut Cx,
    index: usize,
    name: &str,
    name_span: Span,
    t: &Table,
    schema: Option<&Schema>,
) -> Option<Dimension> {
    cx.keys(t, keys::TUNEVAR, &format!("tuned variable `{name}`"));
    // A misspelt key (`tranform`) already has its error; checking the default against bounds
    // read without that key would only add a second, misleading one.
    let misspelt = t
        .entries
        .iter()
        .any(|e| !keys::TUNEVAR.contains(&e.key.as_str()));
    let var_type = match t.get("type") {
        None => {
            cx.push(d::missing_key(
                "type",
                name_span,
                &format!("tuned variable `{name}`"),
                "type = \"numeric\"",
            ));
            None
        }
        Some(node) => {
            let s = cx.string("type", node)?;
            let t = VarType::parse(s);
            if t.is_none() {
                cx.push(d::unknown_var_type(s, node.span));
            }
            t
        }
    }?;
    let type_span = t.entry("type").map_or(name_span, |e| e.value.span);
    let param = schema.and_then(|s| objective::param(s, name));
    if var_type == VarType::Factor {
        return factor(cx, index, name, name_span, t, param.as_ref(), type_span);
    }

    let transform = match t.get("transform") {
        None => Some(Transform::Id),
        Some(node) => {
            let s = cx.string("transform", node)?;
            match Transform::parse(s) {
                Some(tr) => Some(tr),
                None => {
                    let known: Vec<&str> = Transform::all_names().collect();
                    cx.push(d::unknown_transform(s, node.span, &known));
                    None
                }
            }
        }
    };
    if let Some(levels) = t.entry("levels") {
        cx.push(d::unknown_key(
            "levels",
            levels.key_span,
            &format!("the {} variable `{name}`", type_word(var_type)),
            &["type", "lower", "upper", "transform", "default"],
        ));
    }
    let bound = |cx: &mut Cx, key: &str| match t.get(key) {
        None => {
            cx.push(d::bounds_missing(name, name_span, key));
            None
        }
        Some(node) => {
            let v = cx.literal(key, node)?;
            if var_type == VarType::Integer && v.fract() != 0.0 {
                cx.push(d::bounds_fractional(name, node.span, v));
                return None;
            }
            Some((v, node.span))
        }
    };
    let lower = bound(cx, "lower");
    let upper = bound(cx, "upper");
    let ((lower, lspan), (upper, uspan), transform) = (lower?, upper?, transform?);
    if lower >= upper {
        cx.push(d::bounds_inverted(name, (lower, lspan), (upper, uspan)));
        return None;
    }
    let bounds_span = Span::new(lspan.start.min(uspan.start), lspan.end.max(uspan.end));
    let (natural_lower, natural_upper) = transform.natural_bounds(lower, upper);
    if matches!(
        transform,
        Transform::Pow10 | Transform::Pow2 | Transform::Pow10Round | Transform::Pow2Round
    ) && lower > 0.0
        && upper < 1.0
    {
        cx.push(d::bounds_natural_scale(
            name,
            bounds_span,
            transform.name(),
            lower,
            upper,
        ));
    }
    let mut ok = true;
    if let Some(p) = &param {
        let mut probe = Cx {
            diags: Vec::new(),
            src: cx.src,
        };
        // With a misspelt key the bounds may be read without their transform: their fit to
        // the objective's domain is not checked until the key is fixed.
        let target = if misspelt { &mut probe } else { &mut *cx };
        ok &= objective::tuned_fits(
            target,
            name,
            p,
            var_type,
            transform,
            (natural_lower, natural_upper),
            bounds_span,
            type_span,
        );
    }
    let mut dim = Dimension {
        index,
        name: name.to_string(),
        var_type,
        transform,
        lower,
        upper,
        natural_lower,
        natural_upper,
        levels: Vec::new(),
        default: None,
    };
    match t.entry("default") {
        Some(e) => {
            let v = cx.literal("default", &e.value)?;
            if misspelt {
                let mut probe = Cx {
                    diags: Vec::new(),
                    src: cx.src,
                };
                dim.default = numeric_default(&mut probe, &dim, v, e.value.span);
            } else {
                dim.default = Some(numeric_default(cx, &dim, v, e.value.span)?);
            }
        }
        None => {
            if let Some(v) = param
                .as_ref()
                .and_then(|p| p.default.clone())
                .and_then(|v| v.as_f64())
            {
                let mut probe = Cx {
                    diags: Vec::new(),
                    src: cx.src,
                };
                match numeric_default(&mut probe, &dim, v, name_span) {
                    Some(def) if probe.diags.is_empty() => dim.default = Some(def),
                    _ => cx.push(d::default_schema_outside(
                        name,
                        name_span,
                        &crate::numfmt::fmt_num(v),
                    )),
                }
            }
        }
    }
    ok.then_some(dim)
}

fn type_word(t: VarType) -> &'static str {
    t.name()
}

/// Converts a natural-scale default into the tuning scale and checks it against the bounds
/// in both scales.
fn numeric_default(cx: &mut Cx, dim: &Dimension, v: f64, span: Span) -> Option<DefaultValue> {
    let out_of_bounds = |cx: &mut Cx, tuning: Option<f64>| {
        cx.push(d::default_out_of_bounds(
            &dim.name,
            span,
            &crate::numfmt::fmt_num(v),
            tuning,
            (dim.lower, dim.upper),
            (dim.natural_lower, dim.natural_upper),
        ));
        None
    };
    let Some(mut tuning) = dim.transform.invert(v) else {
        return out_of_bounds(cx, None);
    };
    if dim.var_type == VarType::Integer || dim.transform.yields_integer() {
        let r = tuning.round_ties_even();
        if (tuning - r).abs() > 1e-9 * r.abs().max(1.0) {
            if dim.var_type == VarType::Integer && tuning >= dim.lower && tuning <= dim.upper {
                cx.push(d::default_off_grid(&dim.name, span, v, tuning));
                return None;
            }
        } else {
            tuning = r;
        }
    }
    // Round-off of log10 and friends must not push an edge default out of its bounds.
    let tol = 1e-12 * (dim.upper - dim.lower).abs().max(1.0);
    if tuning < dim.lower - tol || tuning > dim.upper + tol {
        return out_of_bounds(cx, Some(tuning));
    }
    let tuning = tuning.clamp(dim.lower, dim.upper);
    // Integers show the value the objective will receive (rounded, transformed); numeric
    // defaults keep the number as written rather than its round trip through log10.
    let natural = if dim.var_type == VarType::Integer || dim.transform.yields_integer() {
        dim.decode(tuning)
    } else {
        Value::Num(v)
    };
    Some(DefaultValue { tuning, natural })
}

fn level_text(v: &Value) -> String {
    v.to_string()
}

fn factor(
    cx: &mut Cx,
    index: usize,
    name: &str,
    name_span: Span,
    t: &Table,
    param: Option<&objective::Param>,
    type_span: Span,
) -> Option<Dimension> {
    for key in ["lower", "upper", "transform"] {
        if let Some(e) = t.entry(key) {
            cx.push(d::factor_ignored_key(name, key, e.key_span));
        }
    }
    let Some(levels_node) = t.get("levels") else {
        cx.push(d::factor_no_levels(name, name_span));
        return None;
    };
    let NodeKind::Array(items) = &levels_node.kind else {
        cx.push(d::wrong_type(
            "levels",
            levels_node.span,
            "an array of levels",
            levels_node.kind_name(),
        ));
        return None;
    };
    if items.is_empty() {
        cx.push(d::factor_no_levels(name, levels_node.span));
        return None;
    }
    let mut levels: Vec<(Value, Span)> = Vec::new();
    // Level text → where it first appeared: one lookup per level, not a scan.
    let mut first_at: std::collections::HashMap<String, Span> = std::collections::HashMap::new();
    let mut ok = true;
    for item in items {
        let Some(v) = cx.value("levels", item, "a string or number") else {
            ok = false;
            continue;
        };
        let text = level_text(&v);
        if let Some(first) = first_at.get(&text) {
            cx.push(d::factor_duplicate_level(name, &text, item.span, *first));
            ok = false;
            continue;
        }
        first_at.insert(text, item.span);
        levels.push((v, item.span));
    }
    if let Some(p) = param {
        ok &= objective::factor_fits(cx, name, p, &levels, type_span);
    }
    let n = levels.len() as f64;
    let mut dim = Dimension {
        index,
        name: name.to_string(),
        var_type: crate::plan::VarType::Factor,
        transform: Transform::Id,
        lower: 1.0,
        upper: n,
        natural_lower: 1.0,
        natural_upper: n,
        levels: levels.iter().map(|(v, _)| v.clone()).collect(),
        default: None,
    };
    let texts: Vec<String> = levels.iter().map(|(v, _)| level_text(v)).collect();
    let find = |v: &Value| texts.iter().position(|l| *l == level_text(v));
    match t.get("default") {
        Some(node) => {
            let v = cx.value("default", node, "one of the levels")?;
            match find(&v) {
                Some(i) => {
                    dim.default = Some(DefaultValue {
                        tuning: (i + 1) as f64,
                        natural: dim.levels[i].clone(),
                    });
                }
                None => {
                    let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
                    cx.push(d::default_not_a_level(
                        name,
                        &level_text(&v),
                        node.span,
                        &refs,
                    ));
                    return None;
                }
            }
        }
        None => {
            if let Some(v) = param.and_then(|p| p.default.clone()) {
                match find(&v) {
                    Some(i) => {
                        dim.default = Some(DefaultValue {
                            tuning: (i + 1) as f64,
                            natural: dim.levels[i].clone(),
                        });
                    }
                    None => cx.push(d::default_schema_outside(name, name_span, &level_text(&v))),
                }
            }
        }
    }
    ok.then_some(dim)
}

/// Fixed variables (natural scale), checked against the objective's domains.
pub(super) fn fixed(
    cx: &mut Cx,
    table: Option<&Table>,
    schema: Option<&Schema>,
) -> IndexMap<String, Value> {
    let mut out = IndexMap::new();
    let Some(table) = table else {
        return out;
    };
    for e in &table.entries {
        let Some(v) = cx.value(&e.key, &e.value, "a number or string") else {
            continue;
        };
        if let Some(s) = schema {
            match objective::param(s, &e.key) {
                Some(p) => objective::fixed_fits(cx, &e.key, &p, &v, e.value.span),
                None => objective::report_unknown(cx, s, &e.key, e.key_span),
            }
        }
        out.insert(e.key.clone(), v);
    }
    out
}

/// Relative variables, parsed, resolved and sorted into dependency order.
pub(super) fn relative(cx: &mut Cx, root: &Table, schema: Option<&Schema>) -> Vec<RelVar> {
    let Some(table) = cx.table_at(root, "relvars") else {
        return Vec::new();
    };
    let mut known: Vec<String> = Vec::new();
    for key in ["tunevars", "fixvars"] {
        if let Some(t) = root.get(key).and_then(Node::as_table) {
            known.extend(t.entries.iter().map(|e| e.key.clone()));
        }
    }
    known.extend(table.entries.iter().map(|e| e.key.clone()));
    let known_refs: Vec<&str> = known.iter().map(String::as_str).collect();
    let mut parsed: Vec<(RelVar, Span, Span)> = Vec::new();
    for e in &table.entries {
        if let Some(s) = schema
            && objective::param(s, &e.key).is_none()
        {
            objective::report_unknown(cx, s, &e.key, e.key_span);
        }
        let Some(text) = cx.string(&e.key, &e.value) else {
            continue;
        };
        let expr = match crate::syntax::expr::parse(text, cx.text_offset(&e.value)) {
            Ok(x) => x,
            Err(diag) => {
                cx.push(diag);
                continue;
            }
        };
        let mut ok = true;
        for n in expr.names() {
            if !known_refs.contains(&n) {
                cx.push(d::unknown_name(
                    n,
                    e.value.span,
                    &known_refs,
                    "a relative variable",
                ));
                ok = false;
            }
        }
        if ok {
            let integer = matches!(expr, Expr::Call(Func::Round | Func::Floor | Func::Ceil, _));
            parsed.push((
                RelVar {
                    name: e.key.clone(),
                    expr,
                    integer,
                },
                e.key_span,
                e.value.span,
            ));
        }
    }
    order(cx, parsed)
}

/// Topological order, stable in declaration order; a cycle is reported once.
fn order(cx: &mut Cx, vars: Vec<(RelVar, Span, Span)>) -> Vec<RelVar> {
    let names: Vec<String> = vars.iter().map(|(r, _, _)| r.name.clone()).collect();
    let deps: Vec<Vec<usize>> = vars
        .iter()
        .map(|(r, _, _)| {
            r.expr
                .names()
                .iter()
                .filter_map(|n| names.iter().position(|m| m == n))
                .collect()
        })
        .collect();
    let mut done = vec![false; vars.len()];
    let mut out = Vec::new();
    loop {
        let next = (0..vars.len()).find(|&i| !done[i] && deps[i].iter().all(|&j| done[j]));
        match next {
            Some(i) => {
                done[i] = true;
                out.push(vars[i].0.clone());
            }
            None => break,
        }
    }
    if let Some(start) = (0..vars.len()).find(|&i| !done[i]) {
        // Walk dependencies among the unresolved ones until a name repeats: that is a cycle.
        let mut path = vec![start];
        let mut at = start;
        while let Some(&nxt) = deps[at].iter().find(|&&j| !done[j]) {
            if let Some(pos) = path.iter().position(|&p| p == nxt) {
                path.drain(..pos);
                break;
            }
            path.push(nxt);
            at = nxt;
        }
        let mut cycle: Vec<String> = path.iter().map(|&i| names[i].clone()).collect();
        cycle.push(names[path[0]].clone());
        let others = path[1..]
            .iter()
            .map(|&i| (vars[i].1, names[i].clone()))
            .collect();
        cx.push(d::relvar_cycle(&cycle, vars[path[0]].2, others));
    }
    out
}

fn is_ident(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// A name may be tuned, fixed or relative, but only one of them, and it must be an identifier.
pub(super) fn declared_once(cx: &mut Cx, root: &Table) {
    let mut seen: std::collections::HashMap<&str, (Span, &str)> = std::collections::HashMap::new();
    for (key, kind) in [
        ("tunevars", "tuned"),
        ("fixvars", "fixed"),
        ("relvars", "relative"),
    ] {
        let Some(t) = root.get(key).and_then(Node::as_table) else {
            continue;
        };
        for e in &t.entries {
            if !is_ident(&e.key) {
                cx.push(d::invalid_name(&e.key, e.key_span));
            }
            if let Some((first, first_kind)) = seen.get(e.key.as_str()) {
                cx.push(d::declared_twice(
                    &e.key, e.key_span, *first, first_kind, kind,
                ));
            } else {
                seen.insert(&e.key, (e.key_span, kind));
            }
        }
    }
}
