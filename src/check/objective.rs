//! Checks against the objective's parameter schema: which names it accepts, which it needs,
//! and whether the declared ranges and values fall inside its natural domains.

use super::Cx;
use crate::diagnostic as d;
use crate::objective::{Domain, ParamKind, Schema};
use crate::plan::VarType;
use crate::syntax::{Node, Span, Table};
use crate::transform::Transform;
use crate::value::Value;

/// One parameter as the checker sees it; `kind: None` accepts anything (`command`).
#[derive(Debug, Clone)]
pub(super) struct Param {
    pub kind: Option<ParamKind>,
    pub default: Option<Value>,
}

/// The index k of a vector parameter name such as `x3`.
fn vector_index(schema: &Schema, name: &str) -> Option<usize> {
    let v = schema.vector.as_ref()?;
    let digits = name.strip_prefix(v.prefix.as_str())?;
    if digits.is_empty() || !digits.chars().all(|c| c.is_ascii_digit()) || digits.starts_with('0') {
        return None;
    }
    digits.parse().ok()
}

pub(super) fn param(schema: &Schema, name: &str) -> Option<Param> {
    if schema.open {
        return Some(Param {
            kind: None,
            default: None,
        });
    }
    if let Some(p) = schema.params.iter().find(|p| p.name == name) {
        return Some(Param {
            kind: Some(p.kind.clone()),
            default: p.default.clone(),
        });
    }
    let v = schema.vector.as_ref()?;
    let k = vector_index(schema, name)?;
    if v.max.is_some_and(|m| k > m) {
        return None;
    }
    Some(Param {
        kind: Some(ParamKind::Numeric(v.domain)),
        default: None,
    })
}

/// Names the objective accepts, for did-you-mean and listings.
fn accepted(schema: &Schema) -> Vec<String> {
    let mut out: Vec<String> = schema.params.iter().map(|p| p.name.clone()).collect();
    if let Some(v) = &schema.vector {
        let upto = v.max.unwrap_or(v.min.max(3));
        out.extend((1..=upto).map(|k| format!("{}{k}", v.prefix)));
    }
    out
}

pub(super) fn report_unknown(cx: &mut Cx, schema: &Schema, name: &str, span: Span) {
    let names = accepted(schema);
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    cx.push(d::unknown_param(name, span, &schema.name, &refs));
}

/// Checks a tuned integer/numeric variable against its parameter; false on an error.
#[allow(clippy::too_many_arguments)]
pub(super) fn tuned_fits(
    cx: &mut Cx,
    name: &str,
    p: &Param,
    var_type: VarType,
    transform: Transform,
    natural: (f64, f64),
    bounds_span: Span,
    type_span: Span,
) -> bool {
    let Some(kind) = &p.kind else { return true };
    let domain = match kind {
        ParamKind::Factor { .. } => {
            cx.push(d::kind_mismatch(
                name,
                type_span,
                type_name(var_type),
                "a factor",
            ));
            return false;
        }
        ParamKind::Integer(dom) => {
            if var_type == VarType::Numeric && !transform.yields_integer() {
                cx.push(d::kind_mismatch(name, type_span, "numeric", "an integer"));
                return false;
            }
            dom
        }
        ParamKind::Numeric(dom) => dom,
    };
    let inside = natural.0.is_finite()
        && natural.1.is_finite()
        && domain.contains(natural.0)
        && domain.contains(natural.1);
    if !inside {
        cx.push(d::bounds_outside_domain(
            name,
            bounds_span,
            transform.name(),
            natural,
            &domain.to_string(),
        ));
        return false;
    }
    true
}

fn type_name(t: VarType) -> &'static str {
    match t {
        VarType::Integer => "integer",
        VarType::Numeric => "numeric",
        VarType::Factor => "a factor",
    }
}

/// Checks a tuned factor's levels against its parameter.
pub(super) fn factor_fits(
    cx: &mut Cx,
    name: &str,
    p: &Param,
    levels: &[(Value, Span)],
    type_span: Span,
) -> bool {
    let Some(kind) = &p.kind else { return true };
    let mut ok = true;
    match kind {
        ParamKind::Factor { levels: known } => {
            let refs: Vec<&str> = known.iter().map(String::as_str).collect();
            for (v, span) in levels {
                if !known.iter().any(|k| *k == v.to_string()) {
                    cx.push(d::factor_unsupported_level(
                        name,
                        &v.to_string(),
                        *span,
                        &refs,
                    ));
                    ok = false;
                }
            }
        }
        ParamKind::Integer(dom) | ParamKind::Numeric(dom) => {
            let integer = matches!(kind, ParamKind::Integer(_));
            for (v, span) in levels {
                match v.as_f64() {
                    None => {
                        cx.push(d::kind_mismatch(
                            name,
                            type_span,
                            "a factor of strings",
                            if integer { "an integer" } else { "a number" },
                        ));
                        return false;
                    }
                    Some(x) if !dom.contains(x) || (integer && x.fract() != 0.0) => {
                        cx.push(d::fixed_outside_domain(
                            name,
                            *span,
                            &v.to_string(),
                            &domain_words(dom, integer),
                        ));
                        ok = false;
                    }
                    Some(_) => {}
                }
            }
        }
    }
    ok
}

fn domain_words(dom: &Domain, integer: bool) -> String {
    if integer {
        format!("a whole number in {dom}")
    } else {
        format!("a number in {dom}")
    }
}

/// Checks a fixed value (or a validation override) against its parameter.
pub(super) fn fixed_fits(cx: &mut Cx, name: &str, p: &Param, v: &Value, span: Span) {
    let Some(kind) = &p.kind else { return };
    match kind {
        ParamKind::Factor { levels } => {
            if !levels.iter().any(|l| *l == v.to_string()) || v.as_str().is_none() {
                let words = format!("one of {}", levels.join(", "));
                cx.push(d::fixed_outside_domain(name, span, &v.to_string(), &words));
            }
        }
        ParamKind::Integer(dom) | ParamKind::Numeric(dom) => {
            let integer = matches!(kind, ParamKind::Integer(_));
            let ok = match v.as_f64() {
                Some(x) => dom.contains(x) && (!integer || x.fract() == 0.0),
                None => false,
            };
            if !ok {
                cx.push(d::fixed_outside_domain(
                    name,
                    span,
                    &v.to_string(),
                    &domain_words(dom, integer),
                ));
            }
        }
    }
}

/// Reports required parameters (and gaps in x1 … xk) that no variable provides.
pub(super) fn required(cx: &mut Cx, schema: &Schema, root: &Table, span: Span, objective: &str) {
    if schema.open {
        return;
    }
    let mut declared: Vec<&str> = Vec::new();
    for key in ["tunevars", "fixvars", "relvars"] {
        if let Some(t) = root.get(key).and_then(Node::as_table) {
            declared.extend(t.entries.iter().map(|e| e.key.as_str()));
        }
    }
    let mut missing: Vec<String> = schema
        .params
        .iter()
        .filter(|p| p.required && !declared.contains(&p.name.as_str()))
        .map(|p| p.name.clone())
        .collect();
    if let Some(v) = &schema.vector {
        let present: Vec<usize> = declared
            .iter()
            .filter_map(|n| vector_index(schema, n))
            .filter(|&k| v.max.is_none_or(|m| k <= m))
            .collect();
        let needed = present.iter().copied().max().unwrap_or(0).max(v.min);
        missing.extend(
            (1..=needed)
                .filter(|k| !present.contains(k))
                .map(|k| format!("{}{k}", v.prefix)),
        );
    }
    if !missing.is_empty() {
        cx.push(d::missing_param(&missing, span, objective));
    }
}
