//! The experiment header, the controls (with SPOT's defaults), the validation block and the
//! command objective's table.

use super::{Cx, ValidationSpec, keys, objective};
use crate::diagnostic as d;
use crate::objective::Schema;
use crate::plan::{
    CommandMode, CommandSpec, Control, DesignControl, DesignKind, Dimension, Experiment,
    Imputation, ImputeMethod, ModelControl, ModelKind, OptimizerControl, OptimizerKind, Severity,
    Target,
};
use crate::syntax::{Node, NodeKind, Span, Table};
use crate::value::Value;
use indexmap::IndexMap;

pub(super) fn experiment(cx: &mut Cx, root: &Table, whole: Span) -> Option<Experiment> {
    let Some(entry) = root.entry("experiment") else {
        cx.push(d::missing_key(
            "experiment",
            whole,
            "the spec",
            "[experiment] name = \"demo\" objective = \"branin\"",
        ));
        return None;
    };
    let t = cx.table_at(root, "experiment")?;
    cx.keys(t, keys::EXPERIMENT, "[experiment]");
    let name = match t.get("name") {
        Some(n) => cx.string("name", n).map(str::to_string),
        None => {
            cx.push(d::missing_key(
                "name",
                entry.key_span,
                "[experiment]",
                "name = \"demo\"",
            ));
            None
        }
    };
    let objective = match t.get("objective") {
        Some(n) => {
            let s = cx.string("objective", n)?;
            let known = crate::objective::names();
            if crate::objective::schema(s).is_none() {
                cx.push(d::unknown_objective(s, n.span, &known));
                None
            } else {
                Some(s.to_string())
            }
        }
        None => {
            cx.push(d::missing_key(
                "objective",
                entry.key_span,
                "[experiment]",
                "objective = \"branin\"",
            ));
            None
        }
    };
    let objective = objective?;
    let objective_span = t.get("objective").map_or(whole, |n| n.span);
    let command = command(cx, root, &objective, objective_span);
    Some(Experiment {
        name: name?,
        objective,
        command: command?,
    })
}

/// The command objective's table: `Some(None)` for other objectives, `None` on errors.
fn command(
    cx: &mut Cx,
    root: &Table,
    objective: &str,
    objective_span: Span,
) -> Option<Option<CommandSpec>> {
    let table = root.entry("objective");
    if objective != crate::objective::command::NAME {
        if let Some(e) = table {
            cx.push(d::command_unexpected(e.key_span, objective));
            return None;
        }
        return Some(None);
    }
    let Some(e) = table else {
        cx.push(d::command_missing(objective_span));
        return None;
    };
    let t = cx.table_at(root, "objective")?;
    cx.keys(t, keys::COMMAND, "the command objective");
    let mut ok = true;
    let argv = match t.get("command") {
        None => {
            cx.push(d::command_missing(e.key_span));
            None
        }
        Some(node) => match &node.kind {
            NodeKind::Array(items) if items.is_empty() => {
                cx.push(d::command_empty(node.span));
                None
            }
            NodeKind::Array(items) => items
                .iter()
                .map(|i| cx.string("command", i).map(str::to_string))
                .collect::<Vec<_>>()
                .into_iter()
                .collect::<Option<Vec<_>>>(),
            _ => {
                cx.push(d::wrong_type(
                    "command",
                    node.span,
                    "an array of strings",
                    node.kind_name(),
                ));
                None
            }
        },
    };
    let mode = match t.get("mode") {
        None => Some(CommandMode::Worker),
        Some(node) => {
            let s = cx.string("mode", node)?;
            let mode = CommandMode::parse(s);
            if mode.is_none() {
                let names = CommandMode::canonical_names();
                cx.push(d::unknown_choice("mode", node.span, s, &names));
            }
            mode
        }
    };
    let timeout = match t.get("timeout") {
        None => Some(None),
        Some(node) => match cx.literal("timeout", node) {
            Some(x) if x > 0.0 => Some(Some(x)),
            Some(x) => {
                cx.push(d::out_of_range("timeout", node.span, x, "(0, ∞) seconds"));
                None
            }
            None => None,
        },
    };
    let mut env = IndexMap::new();
    if let Some(node) = t.get("env") {
        match &node.kind {
            NodeKind::Table(et) => {
                for e in &et.entries {
                    match cx.string(&e.key, &e.value) {
                        Some(v) => {
                            env.insert(e.key.clone(), v.to_string());
                        }
                        None => ok = false,
                    }
                }
            }
            _ => {
                cx.push(d::wrong_type(
                    "env",
                    node.span,
                    "a table of strings",
                    node.kind_name(),
                ));
                ok = false;
            }
        }
    }
    let cwd = match t.get("cwd") {
        None => Some(None),
        Some(node) => cx.string("cwd", node).map(|s| Some(s.to_string())),
    };
    if !ok {
        return None;
    }
    Some(Some(CommandSpec {
        argv: argv?,
        mode: mode?,
        timeout: timeout?,
        env,
        cwd: cwd?,
    }))
}

/// A sub-table of the controls, or its shorthand `design = "lhd"` (just the type).
enum Sub<'a> {
    Absent,
    Type(&'a Node),
    Table(&'a Table),
}

fn sub<'a>(cx: &mut Cx, t: &'a Table, key: &str) -> Option<Sub<'a>> {
    match t.get(key) {
        None => Some(Sub::Absent),
        Some(n) => match &n.kind {
            NodeKind::Table(st) => Some(Sub::Table(st)),
            NodeKind::Str(_) => Some(Sub::Type(n)),
            _ => {
                cx.push(d::wrong_type(key, n.span, "a table", n.kind_name()));
                None
            }
        },
    }
}

impl<'a> Sub<'a> {
    fn get(&self, key: &str) -> Option<&'a Node> {
        match self {
            Sub::Table(t) => t.get(key),
            Sub::Type(n) if key == "type" => Some(n),
            _ => None,
        }
    }
}

/// Where a control key is looked up: a table, or a sub-table given in its shorthand form.
trait Lookup<'a> {
    fn lookup(&self, key: &str) -> Option<&'a Node>;
}

impl<'a> Lookup<'a> for &'a Table {
    fn lookup(&self, key: &str) -> Option<&'a Node> {
        self.get(key)
    }
}

/// A table that may be absent (an absent table sets no key).
impl<'a> Lookup<'a> for Option<&'a Table> {
    fn lookup(&self, key: &str) -> Option<&'a Node> {
        self.and_then(|t| t.get(key))
    }
}

impl<'a> Lookup<'a> for &Sub<'a> {
    fn lookup(&self, key: &str) -> Option<&'a Node> {
        self.get(key)
    }
}

/// The one typed reader of a control key, which names the key once: `default` when `t` does not
/// set `name`, else what `read` makes of its node (`read` gets the name back for its
/// diagnostics); `None` only on an error, which `read` has reported.
fn key<'a, 's, T>(
    cx: &mut Cx<'s>,
    t: impl Lookup<'a>,
    name: &str,
    default: T,
    read: impl FnOnce(&mut Cx<'s>, &str, &'a Node) -> Option<T>,
) -> Option<T> {
    match t.lookup(name) {
        None => Some(default),
        Some(n) => read(cx, name, n),
    }
}

/// Reads an optional node with `read`, falling back to `default`; `None` only on an error.
fn opt<T>(node: Option<&Node>, default: T, read: impl FnOnce(&Node) -> Option<T>) -> Option<T> {
    match node {
        None => Some(default),
        Some(n) => read(n),
    }
}

pub(super) fn control(
    cx: &mut Cx,
    node: Option<&Node>,
    dim: usize,
    dims: &[Option<Dimension>],
) -> Option<Control> {
    let empty = Table::default();
    let t = match node {
        None => &empty,
        Some(n) => match &n.kind {
            NodeKind::Table(t) => t,
            _ => {
                cx.push(d::wrong_type("control", n.span, "a table", n.kind_name()));
                return None;
            }
        },
    };
    cx.keys(t, keys::CONTROL, "[control]");
    let fun_evals = key(cx, t, "fun_evals", 20, |cx, k, n| cx.count(k, n, dim));
    let noise = key(cx, t, "noise", false, Cx::boolean);
    let replicates = key(cx, t, "replicates", 1, |cx, k, n| cx.count(k, n, dim));
    let seed_spot = key(cx, t, "seed_spot", 1, Cx::seed);
    let seed_fun = key(cx, t, "seed_fun", 1, Cx::seed);
    let max_time = key(cx, t, "max_time", None, |cx, k, n| {
        match cx.number(k, n, dim)? {
            x if x > 0.0 => Some(Some(x)),
            x => {
                cx.push(d::out_of_range(k, n.span, x, "(0, ∞) minutes"));
                None
            }
        }
    });
    let plots = key(cx, t, "plots", false, Cx::boolean);
    let jobs = key(cx, t, "jobs", None, |cx, k, n| {
        cx.count(k, n, dim).map(Some)
    });
    let batch = key(cx, t, "batch", 1, |cx, k, n| cx.count(k, n, dim));
    let profile = super::profile::read(cx, t);
    let mut design = design(cx, t, dim, dims);
    let mut model = model(cx, t, dim);
    let mut optimizer = optimizer(cx, t, dim);
    let imputation = imputation(cx, t, dim);
    // Not in SPOT: how many failed evaluations in a row end a run early (0: never).
    let stop_after_failures = key(cx, t, "stop_after_failures", None, |cx, k, n| {
        cx.count_or_zero(k, n, dim).map(Some)
    });
    if let (Some(p), Some(fe), Some(noise), Some(reps)) = (profile, fun_evals, noise, replicates) {
        let (des, m, opt) = (design.as_mut(), model.as_mut(), optimizer.as_mut());
        super::profile::apply(p, t, dim, (fe, noise, reps), des, m, opt);
    }
    let executor = super::executor::executor(cx, t.get("executor"), dim);
    let warm_start = warm_start(cx, t.get("warm_start"));

    if let (Some(false), Some(r)) = (noise, replicates)
        && r > 1
        && let Some(n) = t.get("replicates")
    {
        cx.push(d::replicates_without_noise(n.span, r));
    }
    if let (Some(fe), Some(des)) = (fun_evals, &design) {
        let (configs, initial) = (des.configs(), des.evaluations());
        let span = t
            .get("fun_evals")
            .map(|n| n.span)
            .or_else(|| t.get("design").map(|n| n.span));
        let span = span.unwrap_or_default();
        if initial > fe {
            cx.push(d::design_too_large(
                span,
                initial,
                configs,
                des.replicates,
                fe,
            ));
        } else if initial == fe {
            cx.push(d::no_sequential(span, fe));
        }
    }
    Some(Control {
        profile: profile?,
        fun_evals: fun_evals?,
        noise: noise?,
        replicates: replicates?,
        seed_spot: seed_spot?,
        seed_fun: seed_fun?,
        max_time: max_time?,
        plots: plots?,
        jobs: jobs?,
        batch: batch?,
        design: design?,
        model: model?,
        optimizer: optimizer?,
        imputation: imputation?,
        stop_after_failures: stop_after_failures?,
        executor: executor?,
        warm_start: warm_start?,
    })
}

fn kind_of<T: Copy + PartialEq>(
    cx: &mut Cx,
    node: Option<&Node>,
    default: T,
    known: &[(T, &[&str])],
    unknown: fn(&str, Span, &[&str]) -> d::Diag,
) -> Option<T> {
    opt(node, default, |n| {
        let s = cx.string("type", n)?;
        match known.iter().find(|(_, ns)| ns.contains(&s)) {
            Some((v, _)) => Some(*v),
            None => {
                let names: Vec<&str> = known.iter().map(|(_, ns)| ns[0]).collect();
                cx.push(unknown(s, n.span, &names));
                None
            }
        }
    })
}

fn design(cx: &mut Cx, t: &Table, dim: usize, dims: &[Option<Dimension>]) -> Option<DesignControl> {
    let s = sub(cx, t, "design")?;
    if let Sub::Table(st) = s {
        cx.keys(st, keys::DESIGN, "the design");
    }
    let def = DesignControl::default();
    let kind = kind_of(
        cx,
        s.get("type"),
        def.kind,
        DesignKind::NAMES,
        d::unknown_design,
    );
    let size = key(cx, &s, "size", def.size, |cx, k, n| cx.count(k, n, dim));
    let replicates = key(cx, &s, "replicates", def.replicates, |cx, k, n| {
        cx.count(k, n, dim)
    });
    let retries = key(cx, &s, "retries", def.retries, |cx, k, n| {
        cx.count(k, n, dim)
    });
    let include_defaults = key(
        cx,
        &s,
        "include_defaults",
        def.include_defaults,
        Cx::boolean,
    );
    if include_defaults == Some(true) {
        let missing: Vec<&str> = dims
            .iter()
            .flatten()
            .filter(|d| d.default.is_none())
            .map(|d| d.name.as_str())
            .collect();
        if !missing.is_empty() {
            let span = s
                .get("include_defaults")
                .map(|n| n.span)
                .unwrap_or_default();
            cx.push(d::design_defaults_incomplete(span, &missing));
            return None;
        }
    }
    Some(DesignControl {
        kind: kind?,
        size: size?,
        replicates: replicates?,
        retries: retries?,
        include_defaults: include_defaults?,
    })
}

fn model(cx: &mut Cx, t: &Table, dim: usize) -> Option<ModelControl> {
    let s = sub(cx, t, "model")?;
    if let Sub::Table(st) = s {
        cx.keys(st, keys::MODEL, "the model");
    }
    let def = ModelControl::default();
    let kind = kind_of(
        cx,
        s.get("type"),
        def.kind,
        ModelKind::NAMES,
        d::unknown_model,
    );
    let target = key(cx, &s, "target", def.target, |cx, k, n| {
        let v = cx.string(k, n)?;
        let target = Target::parse(v);
        if target.is_none() {
            cx.push(d::unknown_choice(k, n.span, v, &Target::canonical_names()));
        }
        target
    });
    let use_lambda = key(cx, &s, "use_lambda", def.use_lambda, Cx::boolean);
    let reinterpolate = key(cx, &s, "reinterpolate", def.reinterpolate, Cx::boolean);
    let group_replicates = key(
        cx,
        &s,
        "group_replicates",
        def.group_replicates,
        Cx::boolean,
    );
    let positive = |cx: &mut Cx, k: &str, n: &Node| match cx.number(k, n, dim)? {
        x if x > 0.0 => Some(x),
        x => {
            cx.push(d::out_of_range(k, n.span, x, "(0, ∞)"));
            None
        }
    };
    let theta_lower = key(cx, &s, "theta_lower", 1e-4, positive);
    let theta_upper = key(cx, &s, "theta_upper", 100.0, positive);
    let lambda_lower = key(cx, &s, "lambda_lower", def.log10_lambda.0, |cx, k, n| {
        cx.number(k, n, dim)
    });
    let lambda_upper = key(cx, &s, "lambda_upper", def.log10_lambda.1, |cx, k, n| {
        cx.number(k, n, dim)
    });
    let budget = key(
        cx,
        &s,
        "budget_per_parameter",
        def.budget_per_parameter,
        |cx, k, n| cx.count(k, n, dim),
    );
    let exploit_last = key(cx, &s, "exploit_last", def.exploit_last, |cx, k, n| {
        cx.count_or_zero(k, n, dim)
    });
    let exploit_jitter = key(
        cx,
        &s,
        "exploit_jitter",
        def.exploit_jitter,
        |cx, k, n| match cx.number(k, n, dim)? {
            x if (0.0..=0.01).contains(&x) => Some(x),
            x => {
                cx.push(d::out_of_range(k, n.span, x, "[0, 0.01]"));
                None
            }
        },
    );
    let escape = key(cx, &s, "escape", def.escape, |cx, k, n| {
        match cx.number(k, n, dim)? {
            x if (0.0..1.0).contains(&x) => Some(x),
            x => {
                cx.push(d::out_of_range(k, n.span, x, "[0, 1)"));
                None
            }
        }
    });
    let compress_tail = key(cx, &s, "compress_tail", def.compress_tail, Cx::boolean);
    let warm_fit = key(cx, &s, "warm_fit", def.warm_fit, |cx, k, n| {
        match cx.number(k, n, dim)? {
            x if (0.0..=100.0).contains(&x) => Some(x),
            x => {
                cx.push(d::out_of_range(k, n.span, x, "[0, 100]"));
                None
            }
        }
    });
    if let (Some(e), Some(t), Some(n)) = (escape, target, s.get("escape"))
        && e > 0.0
        && t != Target::Ei
    {
        let name = if t == Target::Y { "y" } else { "s" };
        cx.push(d::escape_without_ei(n.span, name));
    }
    let ordered = |cx: &mut Cx, lo: Option<f64>, hi: Option<f64>, key: &str| match (lo, hi) {
        (Some(a), Some(b)) if a >= b => {
            let span = s
                .get(key)
                .or_else(|| s.get("type"))
                .map(|n| n.span)
                .unwrap_or_default();
            cx.push(d::out_of_range(
                key,
                span,
                a,
                &format!("values below the upper bound {}", crate::numfmt::fmt_num(b)),
            ));
            None
        }
        (Some(a), Some(b)) => Some((a, b)),
        _ => None,
    };
    let theta = ordered(cx, theta_lower, theta_upper, "theta_lower");
    let lambda = ordered(cx, lambda_lower, lambda_upper, "lambda_lower");
    Some(ModelControl {
        kind: kind?,
        target: target?,
        use_lambda: use_lambda?,
        reinterpolate: reinterpolate?,
        log10_theta: theta.map(|(a, b)| (a.log10(), b.log10()))?,
        log10_lambda: lambda?,
        budget_per_parameter: budget?,
        exploit_last: exploit_last?,
        exploit_jitter: exploit_jitter?,
        escape: escape?,
        group_replicates: group_replicates?,
        warm_fit: warm_fit?,
        compress_tail: compress_tail?,
    })
}

fn optimizer(cx: &mut Cx, t: &Table, dim: usize) -> Option<OptimizerControl> {
    let s = sub(cx, t, "optimizer")?;
    if let Sub::Table(st) = s {
        cx.keys(st, keys::OPTIMIZER, "the optimizer");
    }
    let kind = kind_of(
        cx,
        s.get("type"),
        OptimizerKind::Lhd,
        OptimizerKind::NAMES,
        d::unknown_optimizer,
    )?;
    let def = OptimizerControl::spot(kind, dim);
    let fun_evals = key(cx, &s, "fun_evals", def.fun_evals, |cx, k, n| {
        cx.count(k, n, dim)
    });
    let population = key(cx, &s, "population", def.population, |cx, k, n| {
        cx.count(k, n, dim)
    });
    let unit = |cx: &mut Cx, key: &str, default: f64, lo_open: bool, hi: f64| {
        opt(s.get(key), default, |n| match cx.number(key, n, dim)? {
            x if (if lo_open { x > 0.0 } else { x >= 0.0 }) && x <= hi => Some(x),
            x => {
                let range = format!(
                    "{}0, {}]",
                    if lo_open { "(" } else { "[" },
                    crate::numfmt::fmt_num(hi)
                );
                cx.push(d::out_of_range(key, n.span, x, &range));
                None
            }
        })
    };
    let f = unit(cx, "f", def.f, true, 2.0);
    let cr = unit(cx, "cr", def.cr, false, 1.0);
    let restarts = key(cx, &s, "restarts", def.restarts, |cx, k, n| {
        cx.count(k, n, dim)
    });
    let polish = key(cx, &s, "polish", def.polish, |cx, k, n| {
        cx.count_or_zero(k, n, dim)
    });
    let multistart = key(cx, &s, "multistart", def.multistart, |cx, k, n| {
        cx.count_or_zero(k, n, dim)
    });
    if kind == OptimizerKind::De
        && let Some(p) = population
        && p < 4
        && let Some(n) = s.get("population")
    {
        cx.push(d::out_of_range(
            "population",
            n.span,
            p as f64,
            "[4, ∞) (DE needs four members)",
        ));
        return None;
    }
    Some(OptimizerControl {
        kind,
        fun_evals: fun_evals?,
        population: population?,
        f: f?,
        cr: cr?,
        restarts: restarts?,
        polish: polish?,
        multistart: multistart?,
    })
}

fn imputation(cx: &mut Cx, t: &Table, dim: usize) -> Option<Imputation> {
    let Some(node) = t.get("imputation") else {
        return Some(Imputation {
            method: ImputeMethod::Max,
            penalty: 3.0,
        });
    };
    let NodeKind::Table(st) = &node.kind else {
        cx.push(d::wrong_type(
            "imputation",
            node.span,
            "a table",
            node.kind_name(),
        ));
        return None;
    };
    cx.keys(st, keys::IMPUTATION, "the imputation");
    let def = Imputation::default();
    let method = key(cx, st, "method", def.method, |cx, k, n| {
        let v = cx.string(k, n)?;
        let method = ImputeMethod::parse(v);
        if method.is_none() {
            let names = ImputeMethod::canonical_names();
            cx.push(d::unknown_choice(k, n.span, v, &names));
        }
        method
    });
    let penalty = key(cx, st, "penalty", def.penalty, |cx, k, n| {
        match cx.number(k, n, dim)? {
            x if x >= 0.0 => Some(x),
            x => {
                cx.push(d::out_of_range(k, n.span, x, "[0, ∞)"));
                None
            }
        }
    });
    Some(Imputation {
        method: method?,
        penalty: penalty?,
    })
}

pub(super) fn validation(
    cx: &mut Cx,
    node: &Node,
    dim: usize,
    fixed: &IndexMap<String, Value>,
    schema: Option<&Schema>,
) -> Option<ValidationSpec> {
    let NodeKind::Table(t) = &node.kind else {
        cx.push(d::wrong_type(
            "validation",
            node.span,
            "a table",
            node.kind_name(),
        ));
        return None;
    };
    cx.keys(t, keys::VALIDATION, "[validation]");
    let replicates = key(cx, t, "replicates", 10, |cx, k, n| cx.count(k, n, dim));
    let mut overrides = IndexMap::new();
    let mut ok = true;
    if let Some(ft) = cx.table_at(t, "fixvars") {
        for e in &ft.entries {
            let Some(v) = cx.value(&e.key, &e.value, "a number or string") else {
                ok = false;
                continue;
            };
            if !fixed.contains_key(&e.key) {
                cx.push(d::validation_not_fixed(&e.key, e.key_span));
                ok = false;
                continue;
            }
            if let Some(p) = schema.and_then(|s| objective::param(s, &e.key)) {
                objective::fixed_fits(cx, &e.key, &p, &v, e.value.span);
            }
            overrides.insert(e.key.clone(), v);
        }
    }
    let sev = match t.get("severity") {
        None => None,
        Some(n) => match &n.kind {
            NodeKind::Table(st) => Some(st),
            _ => {
                cx.push(d::wrong_type("severity", n.span, "a table", n.kind_name()));
                ok = false;
                None
            }
        },
    };
    if let Some(st) = sev {
        cx.keys(st, keys::SEVERITY, "the severity");
    }
    let prob = |cx: &mut Cx, k: &str, n: &Node| match cx.number(k, n, dim)? {
        x if x > 0.0 && x < 1.0 => Some(x),
        x => {
            cx.push(d::out_of_range(k, n.span, x, "(0, 1)"));
            None
        }
    };
    let alpha = key(cx, sev, "alpha", 0.05, prob);
    let beta = key(cx, sev, "beta", 0.2, prob);
    let delta = key(cx, sev, "delta", None, |cx, k, n| {
        match cx.number(k, n, dim)? {
            x if x > 0.0 => Some(Some(x)),
            x => {
                cx.push(d::out_of_range(k, n.span, x, "(0, ∞)"));
                None
            }
        }
    });
    if !ok {
        return None;
    }
    Some(ValidationSpec {
        replicates: replicates?,
        fixed: overrides,
        severity: Severity {
            alpha: alpha?,
            beta: beta?,
            delta: delta?,
        },
    })
}

/// `control.warm_start`: a list of paths (strings) of earlier run folders or journals. What
/// they hold is checked by `spotlang check` and `run` against the files (cli/warm.rs); here
/// only the form.
fn warm_start(cx: &mut Cx, node: Option<&Node>) -> Option<Vec<String>> {
    let Some(n) = node else {
        return Some(Vec::new());
    };
    let NodeKind::Array(items) = &n.kind else {
        cx.push(d::wrong_type(
            "warm_start",
            n.span,
            "an array of paths",
            n.kind_name(),
        ));
        return None;
    };
    let mut out = Vec::with_capacity(items.len());
    let mut ok = true;
    for item in items {
        match cx.string("warm_start", item) {
            Some("") => {
                cx.push(d::wrong_type(
                    "warm_start",
                    item.span,
                    "a non-empty path",
                    "an empty string",
                ));
                ok = false;
            }
            Some(s) => out.push(s.to_string()),
            None => ok = false,
        }
    }
    ok.then_some(out)
}
