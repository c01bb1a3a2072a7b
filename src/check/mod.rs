//! Semantic checks of a parsed spec against its objective's schema.
//!
//! [`check`] walks the [`Doc`] once, collecting every problem it finds (it never stops at the
//! first) and building a [`CheckedSpec`] alongside. When no error was found the spec is
//! complete: [`crate::frontend::compile`] turns it into a plan without failing.

mod controls;
mod executor;
pub mod keys;
pub mod limits;
mod objective;
mod profile;
mod vars;

use crate::diagnostic::{self as d, Diag};
use crate::plan::{Control, Dimension, Experiment, RelVar, Severity};
use crate::syntax::{Doc, Node, NodeKind, Span, Table};
use crate::value::Value;
use indexmap::IndexMap;

/// A spec that passed every check, in plan terms; budget, seeds and deviations are derived by
/// `compile`.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedSpec {
    pub experiment: Experiment,
    pub dimensions: Vec<Dimension>,
    pub fixed: IndexMap<String, Value>,
    pub relative: Vec<RelVar>,
    pub control: Control,
    pub validation: Option<ValidationSpec>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ValidationSpec {
    pub replicates: usize,
    pub fixed: IndexMap<String, Value>,
    pub severity: Severity,
}

/// Checks a parsed spec. `src` is the text it was parsed from (for the exact position of
/// expressions inside strings). Returns the checked spec only when there are no errors;
/// warnings come back either way.
pub fn check(doc: &Doc, src: &str) -> (Option<CheckedSpec>, Vec<Diag>) {
    let mut cx = Cx {
        diags: Vec::new(),
        src,
    };
    let spec = run(&mut cx, doc);
    let ok = !cx.diags.iter().any(Diag::is_error);
    (spec.filter(|_| ok), cx.diags)
}

fn run(cx: &mut Cx, doc: &Doc) -> Option<CheckedSpec> {
    let root = &doc.root;
    cx.keys(root, keys::TOP, "the spec");
    let whole = Span::new(0, cx.src.len().min(1));
    let experiment = controls::experiment(cx, root, whole);
    let objective_span = root
        .get("experiment")
        .and_then(Node::as_table)
        .and_then(|t| t.get("objective"))
        .map_or(whole, |n| n.span);
    let schema = experiment
        .as_ref()
        .and_then(|e| crate::objective::schema(&e.objective));

    if !limits::dimensions(cx, root, whole) {
        return None;
    }
    let tunevars = cx.table_at(root, "tunevars");
    let dimensions = vars::tuned(cx, tunevars, schema.as_ref());
    let dim = tunevars.map_or(0, |t| t.entries.len());
    if dim == 0 {
        let span = root.entry("experiment").map_or(whole, |e| e.key_span);
        cx.push(d::no_tuned_variables(span));
    }
    let fixvars = cx.table_at(root, "fixvars");
    let fixed = vars::fixed(cx, fixvars, schema.as_ref());
    let relative = vars::relative(cx, root, schema.as_ref());
    vars::declared_once(cx, root);
    if let (Some(s), Some(e)) = (&schema, &experiment) {
        objective::required(cx, s, root, objective_span, &e.objective);
    }
    let control = controls::control(cx, root.get("control"), dim, &dimensions);
    let validation = root
        .get("validation")
        .and_then(|v| controls::validation(cx, v, dim, &fixed, schema.as_ref()));
    if let Some(entry) = root.entry("validation") {
        let missing: Vec<&str> = dimensions
            .iter()
            .flatten()
            .filter(|d| d.default.is_none())
            .map(|d| d.name.as_str())
            .collect();
        if !missing.is_empty() {
            cx.push(d::validation_no_default(entry.key_span, &missing));
        }
    }
    let spec = CheckedSpec {
        experiment: experiment?,
        dimensions: dimensions.into_iter().collect::<Option<Vec<_>>>()?,
        fixed,
        relative,
        control: control?,
        validation,
    };
    limits::spec(cx, root, whole, &spec);
    Some(spec)
}

/// The checker's state: the diagnostics so far and the source.
pub(crate) struct Cx<'s> {
    diags: Vec<Diag>,
    src: &'s str,
}

impl<'s> Cx<'s> {
    fn push(&mut self, d: Diag) {
        self.diags.push(d);
    }

    /// Reports every key of `table` that is not in `allowed`.
    fn keys(&mut self, table: &Table, allowed: &[&str], context: &str) {
        for e in &table.entries {
            if allowed.contains(&e.key.as_str()) {
                continue;
            }
            match keys::r_name(&e.key, allowed) {
                Some(snake) => self.push(d::spot_r_name(&e.key, e.key_span, snake)),
                None => self.push(d::unknown_key(&e.key, e.key_span, context, allowed)),
            }
        }
    }

    /// The sub-table `key` of `table`, reporting a value of another kind.
    fn table_at<'t>(&mut self, table: &'t Table, key: &str) -> Option<&'t Table> {
        let node = table.get(key)?;
        match &node.kind {
            NodeKind::Table(t) => Some(t),
            _ => {
                self.push(d::wrong_type(key, node.span, "a table", node.kind_name()));
                None
            }
        }
    }

    fn string<'n>(&mut self, key: &str, node: &'n Node) -> Option<&'n str> {
        match &node.kind {
            NodeKind::Str(s) => Some(s),
            _ => {
                self.push(d::wrong_type(key, node.span, "a string", node.kind_name()));
                None
            }
        }
    }

    fn boolean(&mut self, key: &str, node: &Node) -> Option<bool> {
        match node.kind {
            NodeKind::Bool(b) => Some(b),
            _ => {
                self.push(d::wrong_type(
                    key,
                    node.span,
                    "`true` or `false`",
                    node.kind_name(),
                ));
                None
            }
        }
    }

    /// A number literal (bounds, defaults: no expressions).
    fn literal(&mut self, key: &str, node: &Node) -> Option<f64> {
        match node.as_f64() {
            Some(x) if x.is_finite() => Some(x),
            Some(x) => {
                self.push(d::out_of_range(key, node.span, x, "the finite numbers"));
                None
            }
            None => {
                self.push(d::wrong_type(key, node.span, "a number", node.kind_name()));
                None
            }
        }
    }

    /// A natural-scale value (fixed variable, level, default of a factor): a finite number or
    /// a string.
    fn value(&mut self, key: &str, node: &Node, expected: &str) -> Option<Value> {
        if let NodeKind::Float(x) = node.kind
            && !x.is_finite()
        {
            self.push(d::out_of_range(key, node.span, x, "the finite numbers"));
            return None;
        }
        let v = value_of(node);
        if v.is_none() {
            self.push(d::wrong_type(key, node.span, expected, node.kind_name()));
        }
        v
    }

    /// Where the text of a string node starts in the source (after its opening quote).
    fn text_offset(&self, node: &Node) -> usize {
        let at = node.span.start;
        match self.src.as_bytes().get(at) {
            Some(b'"' | b'\'') => at + 1,
            _ => at,
        }
    }

    /// A number, or an expression over `dim` (a string in TOML, bare in `.spot`).
    fn number(&mut self, key: &str, node: &Node, dim: usize) -> Option<f64> {
        match &node.kind {
            NodeKind::Int(_) | NodeKind::Float(_) => self.literal(key, node),
            NodeKind::Str(text) => {
                let expr = match crate::syntax::expr::parse(text, self.text_offset(node)) {
                    Ok(e) => e,
                    Err(diag) => {
                        self.push(diag);
                        return None;
                    }
                };
                for name in expr.names() {
                    if name != "dim" {
                        self.push(d::unknown_name(name, node.span, &["dim"], "a control"));
                        return None;
                    }
                }
                match expr.eval(&|_| Some(dim as f64)) {
                    Ok(v) => Some(v),
                    Err(e) => {
                        self.push(d::expression_syntax(node.span, e.to_string()));
                        None
                    }
                }
            }
            _ => {
                self.push(d::wrong_type(key, node.span, "a number", node.kind_name()));
                None
            }
        }
    }

    /// A positive whole number, possibly written as an expression over `dim`.
    fn count(&mut self, key: &str, node: &Node, dim: usize) -> Option<usize> {
        let v = self.number(key, node, dim)?;
        if v.fract() != 0.0 {
            self.push(d::not_integer(key, node.span, v));
            None
        } else if v < 1.0 {
            self.push(d::not_positive(key, node.span, v));
            None
        } else if v > 1e15 {
            self.push(d::out_of_range(key, node.span, v, "[1, 10^15]"));
            None
        } else {
            Some(v as usize)
        }
    }

    /// A whole number ≥ 0 (0 switches a feature off), possibly an expression over `dim`.
    fn count_or_zero(&mut self, key: &str, node: &Node, dim: usize) -> Option<usize> {
        match self.number(key, node, dim)? {
            0.0 => Some(0),
            v if v < 0.0 => {
                self.push(d::out_of_range(key, node.span, v, "[0, 10^15]"));
                None
            }
            _ => self.count(key, node, dim),
        }
    }

    /// A seed: a whole number ≥ 0.
    fn seed(&mut self, key: &str, node: &Node) -> Option<u64> {
        match node.kind {
            NodeKind::Int(i) if i >= 0 => Some(i as u64),
            NodeKind::Int(i) => {
                self.push(d::out_of_range(key, node.span, i as f64, "[0, 2^63)"));
                None
            }
            _ => {
                self.push(d::wrong_type(
                    key,
                    node.span,
                    "a whole number",
                    node.kind_name(),
                ));
                None
            }
        }
    }
}

/// A natural-scale value of a fixed variable or level, as the objective will see it.
fn value_of(node: &Node) -> Option<Value> {
    match &node.kind {
        NodeKind::Int(i) => Some(Value::Int(*i)),
        NodeKind::Float(x) => Some(Value::Num(*x)),
        NodeKind::Str(s) => Some(Value::Str(s.clone())),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use crate::frontend::compile_str;
    use crate::syntax::Format;
    use crate::value::Value;

    fn plan(src: &str) -> crate::plan::Plan {
        let out = compile_str(src, Format::Spot);
        assert!(!out.has_errors(), "{:?}", out.diags);
        out.plan.expect("compiles")
    }

    #[test]
    fn relvars_sort_by_dependency_not_declaration() {
        let p = plan(
            "experiment e { objective command { run = [\"x\"] }\n tune a : numeric [0, 1]\n rel c = b * 2\n rel b = floor(a + 1)\n }",
        );
        let order: Vec<&str> = p.relative.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(order, ["b", "c"]);
        assert!(p.relative[0].integer && !p.relative[1].integer);
        let params = p.params(&[0.5], None).unwrap();
        assert_eq!(params["b"], Value::Int(1));
        assert_eq!(params["c"], Value::Num(2.0));
    }

    #[test]
    fn schema_defaults_fill_in_through_the_transform() {
        let p = plan(
            "experiment e { objective ddpg_pendulum\n tune gamma : numeric [-4, -1] via 1-10^x\n tune num_hidden : integer [3, 9] via 2^x default 128\n tune activation : factor {swish, relu} }",
        );
        let g = p.dimensions[0].default.as_ref().unwrap();
        assert!((g.tuning - (-2.0)).abs() < 1e-12, "gamma 0.99 is 1 - 10^-2");
        assert_eq!(g.natural, Value::Num(0.99));
        let u = p.dimensions[1].default.as_ref().unwrap();
        assert_eq!((u.tuning, u.natural.clone()), (7.0, Value::Num(128.0)));
        let a = p.dimensions[2].default.as_ref().unwrap();
        assert_eq!(
            (a.tuning, a.natural.clone()),
            (2.0, Value::Str("relu".into()))
        );
    }

    #[test]
    fn edge_defaults_survive_round_off() {
        // log10(0.1) is -0.9999999999999998 or -1 depending on the platform's libm; either way
        // the default sits on the bound.
        let p = plan(
            "experiment e { objective ddpg_pendulum\n tune tau : numeric [-4, -1] via 10^x default 0.1 }",
        );
        let d = p.dimensions[0].default.as_ref().unwrap();
        assert!(d.tuning <= -1.0 && d.tuning > -1.0 - 1e-12);
    }

    #[test]
    fn noise_off_iterations_ignore_replicates() {
        let p = plan(
            "experiment e { objective branin\n tune x1 : numeric [-5, 10]\n tune x2 : numeric [0, 15]\n control { fun_evals = 25 batch = 2 } }",
        );
        assert_eq!(p.budget.sequential_evaluations, 15);
        assert_eq!(p.budget.max_iterations, 8);
        assert!(p.deviations.iter().any(|d| d.contains("D9")));
    }
}
