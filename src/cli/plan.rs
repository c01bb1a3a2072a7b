//! `spotlang plan FILE [--format text|json]`: the compiled plan (`--diff A B`: how two
//! specs' plans differ, `src/cli/diff.rs`).
//!
//! `json` is the pretty JSON of the [`Plan`] (byte-identical for a TOML spec and its `.spot`
//! twin); `text` lays the search space out as the book's Table 11.1 does (name, type, default,
//! transformation, bounds in both scales), then the controls and the budget.

use crate::frontend::load;
use crate::numfmt::fmt_num;
use crate::plan::Plan;
use crate::report::plan_text::{controls, search_space};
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
    #[arg(required_unless_present = "diff")]
    pub file: Option<PathBuf>,
    #[arg(long, value_enum, default_value = "text")]
    pub format: PlanFormat,
    /// Compare the compiled plans of two specs instead: every key that differs, as a rerun
    /// into a run folder of A with spec B would list it.
    #[arg(long, num_args = 2, value_names = ["A", "B"], conflicts_with = "file")]
    pub diff: Option<Vec<PathBuf>>,
}

pub fn run(args: Args) -> ExitCode {
    if let Some(pair) = &args.diff {
        return super::diff::run(pair, args.format == PlanFormat::Json);
    }
    let Some(file) = &args.file else {
        eprintln!("spotlang plan: a spec file, or --diff A B, is needed");
        return ExitCode::from(super::EXIT_USAGE);
    };
    match load(file) {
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
            c.mode.name(),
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
