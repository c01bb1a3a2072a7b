//! `spotlang plan FILE [--format text|json]`: the compiled plan.
//!
//! `json` is the pretty JSON of the [`Plan`] (byte-identical for a TOML spec and its `.spot`
//! twin); `text` lays the search space out as the book's Table 11.1 does (name, type, default,
//! transformation, bounds in both scales), then the controls and the budget.

use crate::frontend::load;
use crate::numfmt::fmt_num;
use crate::plan::{Plan, Target, VarType};
use std::fmt::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PlanFormat {
    Text,
    Json,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The spec file.
    pub file: PathBuf,
    #[arg(long, value_enum, default_value = "text")]
    pub format: PlanFormat,
}

pub fn run(args: Args) -> ExitCode {
    match load(&args.file) {
        Ok(l) => {
            eprint!("{}", l.warnings);
            match args.format {
                PlanFormat::Json => match to_json(&l.plan) {
                    Ok(s) => println!("{s}"),
                    Err(e) => {
                        eprintln!("cannot serialize the plan: {e}");
                        return ExitCode::from(super::EXIT_ERRORS);
                    }
                },
                PlanFormat::Text => print!("{}", to_text(&l.plan)),
            }
            ExitCode::from(super::EXIT_OK)
        }
        Err(f) => {
            eprint!("{}", f.rendered);
            ExitCode::from(if f.io {
                super::EXIT_USAGE
            } else {
                super::EXIT_ERRORS
            })
        }
    }
}

/// The plan as pretty JSON (what `plan.json` in a run folder holds).
pub fn to_json(plan: &Plan) -> serde_json::Result<String> {
    serde_json::to_string_pretty(plan)
}

fn type_name(t: VarType) -> &'static str {
    match t {
        VarType::Integer => "integer",
        VarType::Numeric => "numeric",
        VarType::Factor => "factor",
    }
}

/// Numbers in tables: at most six significant digits.
fn short(x: f64) -> String {
    fmt_num(x)
}

fn table(rows: &[Vec<String>]) -> String {
    let widths = crate::report::tables::column_widths(rows);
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
                d.levels.first().map_or("-".into(), |v| v.to_string()),
                d.levels.last().map_or("-".into(), |v| v.to_string()),
            )
        } else {
            (short(d.natural_lower), short(d.natural_upper))
        };
        rows.push(vec![
            (d.index + 1).to_string(),
            d.name.clone(),
            type_name(d.var_type).into(),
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
        format!("{:?}", c.design.kind).to_lowercase(),
        c.design.size,
        c.design.replicates,
        c.design.retries,
        c.design.include_defaults
    );
    let target = match c.model.target {
        Target::Y => "y",
        Target::S => "s",
        Target::Ei => "ei",
    };
    let _ = writeln!(
        out,
        "  model {}: target {target}, use_lambda {}, reinterpolate {}, log10 theta [{}, {}], log10 lambda [{}, {}], {} evaluations per hyperparameter{}",
        format!("{:?}", c.model.kind).to_lowercase(),
        c.model.use_lambda,
        c.model.reinterpolate,
        fmt_num(c.model.log10_theta.0),
        fmt_num(c.model.log10_theta.1),
        fmt_num(c.model.log10_lambda.0),
        fmt_num(c.model.log10_lambda.1),
        c.model.budget_per_parameter,
        if c.model.exploit_last > 0 {
            format!(
                ", target y for the last {} evaluations",
                c.model.exploit_last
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
        }
    );
    let _ = writeln!(
        out,
        "  optimizer {}: fun_evals {}, population {}, F {}, CR {}, restarts {}{}",
        format!("{:?}", c.optimizer.kind).to_lowercase(),
        c.optimizer.fun_evals,
        c.optimizer.population,
        fmt_num(c.optimizer.f),
        fmt_num(c.optimizer.cr),
        c.optimizer.restarts,
        if c.optimizer.polish > 0 {
            format!(", Nelder–Mead polish {}", c.optimizer.polish)
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        out,
        "  imputation {}, penalty {}",
        format!("{:?}", c.imputation.method).to_lowercase(),
        fmt_num(c.imputation.penalty)
    );
    out
}

/// The text form of a plan.
pub fn to_text(p: &Plan) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "experiment {} (objective {})",
        p.experiment.name, p.experiment.objective
    );
    if let Some(c) = &p.experiment.command {
        let _ = writeln!(
            out,
            "  command: {}  (mode {}, timeout {})",
            c.argv.join(" "),
            match c.mode {
                crate::plan::CommandMode::Worker => "worker",
                crate::plan::CommandMode::PerEval => "per-eval",
            },
            c.timeout
                .map_or("none".to_string(), |t| format!("{} s", fmt_num(t)))
        );
    }
    let _ = writeln!(
        out,
        "\nsearch space ({} tuned variables; bounds: tuning scale, then natural scale)",
        p.dim()
    );
    out.push_str(&search_space(p));
    let _ = writeln!(out, "\ncontrol");
    out.push_str(&controls(p));
    let b = &p.budget;
    let _ = writeln!(out, "\nbudget");
    let _ = writeln!(
        out,
        "  initial design   {} configurations × {} replicates = {} evaluations",
        b.initial_configs, b.initial_replicates, b.initial_evaluations
    );
    let _ = writeln!(
        out,
        "  sequential       {} evaluations, at most {} iterations",
        b.sequential_evaluations, b.max_iterations
    );
    let _ = writeln!(out, "  total            {} evaluations", b.fun_evals);
    if let Some(v) = &p.validation {
        let _ = writeln!(
            out,
            "  validation       {} evaluations (tuned and default, {} replicates each, seeds {}…{})",
            b.validation_evaluations,
            v.replicates,
            v.seed_start,
            v.seed_start + v.replicates.saturating_sub(1) as u64
        );
        let fixed: Vec<String> = v.fixed.iter().map(|(k, x)| format!("{k} = {x}")).collect();
        let _ = writeln!(out, "\nvalidation");
        if !fixed.is_empty() {
            let _ = writeln!(out, "  overrides: {}", fixed.join(", "));
        }
        let _ = writeln!(
            out,
            "  severity: alpha {}, beta {}, delta {}",
            fmt_num(v.severity.alpha),
            fmt_num(v.severity.beta),
            v.severity.delta.map_or("none".into(), fmt_num)
        );
    }
    if !p.deviations.is_empty() {
        let _ = writeln!(out, "\ndeviations from R's SPOT");
        for d in &p.deviations {
            let _ = writeln!(out, "  - {d}");
        }
    }
    out
}
