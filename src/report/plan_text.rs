//! The plan's search space and controls as text tables: what `spotlang plan` prints and what
//! `report.txt` and `summary.json` repeat.

use crate::numfmt::fmt_num;
use crate::plan::{Plan, VarType};
use std::fmt::Write;

/// Numbers in tables: at most six significant digits.
fn short(x: f64) -> String {
    fmt_num(x)
}

fn table(rows: &[Vec<String>]) -> String {
    let widths = super::tables::column_widths(rows);
    let mut out = String::new();
    for r in rows {
        let line: Vec<String> = r
            .iter()
            .enumerate()
            .map(|(i, s)| format!("{s:<w$}", w = widths[i]))
            .collect();
        let _ = writeln!(out, "  {}", line.join("  ").trim_end());
    }
    out
}

/// The search-space table (the book's Table 11.1): header, then one row per tuned variable,
/// bounds in the tuning and in the natural scale.
pub fn search_space_rows(p: &Plan) -> Vec<Vec<String>> {
    let mut rows = vec![vec![
        "#".into(),
        "name".into(),
        "type".into(),
        "default".into(),
        "(tuning)".into(),
        "transform".into(),
        "lower".into(),
        "upper".into(),
        "natural lower".into(),
        "natural upper".into(),
    ]];
    for d in &p.dimensions {
        let (dn, dt) = match &d.default {
            Some(v) => (v.natural.to_string(), short(v.tuning)),
            None => ("-".into(), "-".into()),
        };
        let (nl, nu) = if d.var_type == VarType::Factor {
            (
                d.levels
                    .first()
                    .map_or("-".into(), std::string::ToString::to_string),
                d.levels
                    .last()
                    .map_or("-".into(), std::string::ToString::to_string),
            )
        } else {
            (short(d.natural_lower), short(d.natural_upper))
        };
        rows.push(vec![
            (d.index + 1).to_string(),
            d.name.clone(),
            d.var_type.name().into(),
            dn,
            dt,
            d.transform.name().into(),
            short(d.lower),
            short(d.upper),
            nl,
            nu,
        ]);
    }
    rows
}

/// The search space as text: the table, factor levels, fixed and relative variables.
pub fn search_space(p: &Plan) -> String {
    let mut out = table(&search_space_rows(p));
    for d in p
        .dimensions
        .iter()
        .filter(|d| d.var_type == VarType::Factor)
    {
        let levels: Vec<String> = d
            .levels
            .iter()
            .enumerate()
            .map(|(i, v)| format!("{}={v}", i + 1))
            .collect();
        let _ = writeln!(out, "  levels of {}: {}", d.name, levels.join(", "));
    }
    if !p.fixed.is_empty() {
        let _ = writeln!(out, "\nfixed");
        for (k, v) in &p.fixed {
            let _ = writeln!(out, "  {k} = {v}");
        }
    }
    if !p.relative.is_empty() {
        let _ = writeln!(out, "\nrelative (in evaluation order)");
        for r in &p.relative {
            let _ = writeln!(
                out,
                "  {} = {}{}",
                r.name,
                r.expr,
                if r.integer { "  (integer)" } else { "" }
            );
        }
    }
    out
}

/// The controls with SPOT's defaults filled in, one indented line per group.
pub fn controls(p: &Plan) -> String {
    let mut out = String::new();
    let c = &p.control;
    let _ = writeln!(
        out,
        "  profile {} (the defaults of every control the spec does not set)",
        c.profile.name()
    );
    let _ = writeln!(
        out,
        "  fun_evals {}  noise {}  replicates {}  seed_spot {}  seed_fun {}",
        c.fun_evals, c.noise, c.replicates, c.seed_spot, c.seed_fun
    );
    let _ = writeln!(
        out,
        "  max_time {}  batch {}  jobs {}  plots {}",
        c.max_time
            .map_or("none".into(), |t| format!("{} min", fmt_num(t))),
        c.batch,
        c.jobs
            .map_or("from the command line".into(), |j| j.to_string()),
        c.plots
    );
    if let Some(n) = c.stop_after_failures {
        let _ = writeln!(out, "  stop_after_failures {n}");
    }
    if !c.executor.is_default() {
        let e = &c.executor;
        let _ = writeln!(
            out,
            "  executor {}  workers {}  retries {}  srun {} (not part of the fingerprint)",
            crate::executor::ExecutorKind::NAMES[e.kind as usize],
            e.workers.map_or("from --jobs".into(), |w| w.to_string()),
            e.retries,
            e.srun_args().join(" ")
        );
    }
    let _ = writeln!(
        out,
        "  design {}: size {}, replicates {}, retries {}, include_defaults {}",
        c.design.kind.name(),
        c.design.size,
        c.design.replicates,
        c.design.retries,
        c.design.include_defaults
    );
    let target = c.model.target.name();
    // The fit's own settings: Kriging's keys, or what the GP does instead (it reads none of
    // them).
    let fit = match c.model.kind {
        crate::plan::ModelKind::Kriging => format!(
            "use_lambda {}, reinterpolate {}, log10 theta [{}, {}], log10 lambda [{}, {}], {} evaluations per hyperparameter",
            c.model.use_lambda,
            c.model.reinterpolate,
            fmt_num(c.model.log10_theta.0),
            fmt_num(c.model.log10_theta.1),
            fmt_num(c.model.log10_lambda.0),
            fmt_num(c.model.log10_lambda.1),
            c.model.budget_per_parameter,
        ),
        crate::plan::ModelKind::Gp => format!(
            "Matérn-5/2 ARD, MAP fit, noise {}",
            if c.noise {
                "fitted"
            } else {
                "fixed at a 1e-6 jitter"
            }
        ),
    };
    let _ = writeln!(
        out,
        "  model {}: target {target}, {fit}{}",
        c.model.kind.name(),
        if c.model.exploit_last > 0 {
            format!(
                ", target y for the last {} evaluations{}",
                c.model.exploit_last,
                if c.model.exploit_jitter > 0.0 && c.model.kind == crate::plan::ModelKind::Gp {
                    format!(" (jitter {:e})", c.model.exploit_jitter)
                } else {
                    String::new()
                }
            )
        } else {
            String::new()
        } + &if c.model.escape > 0.0 {
            format!(
                ", basins set aside below EI {} × range of y",
                fmt_num(c.model.escape)
            )
        } else {
            String::new()
        } + if c.model.group_replicates {
            ", replicates grouped"
        } else {
            ""
        } + if c.model.compress_tail {
            ", upper tail of y compressed"
        } else {
            ""
        } + &if c.model.warm_fit > 0.0 && c.model.kind == crate::plan::ModelKind::Kriging {
            format!(
                ", warm fits (full search at {}% more rows)",
                fmt_num(c.model.warm_fit * 100.0)
            )
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        out,
        "  optimizer {}: fun_evals {}, population {}, F {}, CR {}, restarts {}{}",
        c.optimizer.kind.name(),
        c.optimizer.fun_evals,
        c.optimizer.population,
        fmt_num(c.optimizer.f),
        fmt_num(c.optimizer.cr),
        c.optimizer.restarts,
        if c.optimizer.polish > 0 {
            format!(", Nelder–Mead polish {}", c.optimizer.polish)
        } else {
            String::new()
        } + &if c.optimizer.multistart > 0 {
            format!(", multistart {}", c.optimizer.multistart)
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        out,
        "  imputation {}, penalty {}",
        c.imputation.method.name(),
        fmt_num(c.imputation.penalty)
    );
    out
}
