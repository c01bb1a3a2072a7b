//! From a spec file to a [`Plan`]: read → parse → check → compile.
//!
//! [`load`] is what the CLI calls; [`load_str`] does the same for text in memory (tests, `fmt`).
//! [`compile`] is infallible: everything that could go wrong was reported by the checker.

use super::{Budget, Plan, Validation};
use crate::check::CheckedSpec;
use crate::diagnostic::{self as d, Diag};
use crate::numfmt::fmt_num;
use crate::syntax::{Doc, Format};
use std::io::IsTerminal;
use std::path::Path;

/// A spec that compiled.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub plan: Plan,
    /// The source text, for copying into a run folder.
    pub source: String,
    /// Warnings, rendered for the terminal (empty if none).
    pub warnings: String,
}

/// Why a spec did not compile.
#[derive(Debug, Clone)]
pub struct LoadFailure {
    /// True when the file could not be read (exit code 2), false for diagnostics (exit 1).
    pub io: bool,
    /// Every diagnostic, rendered for the terminal.
    pub rendered: String,
}

/// Everything the front end produced for one source: the parsed document (if it parsed), the
/// plan (if it compiled) and every diagnostic, unrendered.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub doc: Option<Doc>,
    pub plan: Option<Plan>,
    pub diags: Vec<Diag>,
}

impl Outcome {
    pub fn has_errors(&self) -> bool {
        self.diags.iter().any(Diag::is_error)
    }
}

/// Parses, checks and compiles `src`.
pub fn compile_str(src: &str, format: Format) -> Outcome {
    let (doc, mut diags) = crate::syntax::parse(src, format);
    let Some(doc) = doc else {
        return Outcome {
            doc: None,
            plan: None,
            diags,
        };
    };
    // A syntax error comes alone: checking a document the parser had to repair would only
    // bury it under consequences (a missing key, a default out of bounds, …).
    if diags.iter().any(Diag::is_error) {
        return Outcome {
            doc: Some(doc),
            plan: None,
            diags,
        };
    }
    let (checked, more) = crate::check::check(&doc, src);
    diags.extend(more);
    let plan = checked.map(compile);
    Outcome {
        doc: Some(doc),
        plan,
        diags,
    }
}

/// [`load`] for a source in memory; `name` is what diagnostics call the file.
pub fn load_str(name: &str, src: &str, format: Format, color: bool) -> Result<Loaded, LoadFailure> {
    let out = compile_str(src, format);
    let (errors, warnings): (Vec<Diag>, Vec<Diag>) =
        out.diags.into_iter().partition(Diag::is_error);
    match out.plan {
        Some(plan) if errors.is_empty() => Ok(Loaded {
            plan,
            source: src.to_string(),
            warnings: d::render(&warnings, name, src, color),
        }),
        _ => {
            let mut all = errors;
            all.extend(warnings);
            if all.is_empty() {
                all.push(d::internal_bug(
                    Default::default(),
                    "the spec did not compile, yet no error was reported",
                ));
            }
            Err(LoadFailure {
                io: false,
                rendered: d::render(&all, name, src, color),
            })
        }
    }
}

/// Reads a spec file and returns its source text and format, or the rendered reason why not.
pub fn read(path: &Path) -> Result<(String, Format), LoadFailure> {
    let name = path.display().to_string();
    let Some(format) = Format::from_path(path) else {
        return Err(LoadFailure {
            io: true,
            rendered: d::render(&[d::unknown_extension(&name)], &name, "", color()),
        });
    };
    match std::fs::read_to_string(path) {
        Ok(src) => Ok((src, format)),
        Err(e) => Err(LoadFailure {
            io: true,
            rendered: d::render(&[d::unreadable(&name, &e.to_string())], &name, "", color()),
        }),
    }
}

/// Colour only when stderr is a terminal (diagnostics go there).
pub fn color() -> bool {
    std::io::stderr().is_terminal()
}

/// Reads, parses, checks and compiles a `.toml` or `.spot` spec.
pub fn load(path: &Path) -> Result<Loaded, LoadFailure> {
    let (src, format) = read(path)?;
    load_str(&path.display().to_string(), &src, format, color())
}

/// Derives the budget, the validation seeds and the deviations from a checked spec.
pub fn compile(spec: CheckedSpec) -> Plan {
    let c = &spec.control;
    let initial_configs = c.design.size + usize::from(c.design.include_defaults);
    let initial_evaluations = initial_configs.saturating_mul(c.design.replicates);
    let sequential = c.fun_evals.saturating_sub(initial_evaluations);
    let per_iteration = c.evaluations_per_new_point() * c.batch;
    let validation = spec.validation.map(|v| Validation {
        replicates: v.replicates,
        fixed: v.fixed,
        seed_start: c.seed_fun.saturating_add(c.fun_evals as u64),
        severity: v.severity,
    });
    let budget = Budget {
        fun_evals: c.fun_evals,
        initial_configs,
        initial_replicates: c.design.replicates,
        initial_evaluations,
        sequential_evaluations: sequential,
        max_iterations: sequential.div_ceil(per_iteration.max(1)),
        validation_evaluations: validation
            .as_ref()
            .map_or(0, |v| v.replicates.saturating_mul(2)),
    };
    let mut plan = Plan {
        version: super::PLAN_VERSION,
        experiment: spec.experiment,
        dimensions: spec.dimensions,
        fixed: spec.fixed,
        relative: spec.relative,
        control: spec.control,
        budget,
        validation,
        deviations: Vec::new(),
    };
    plan.deviations = deviations(&plan);
    plan
}

/// One sentence for each deliberate deviation from R's SPOT this plan relies on.
pub fn deviations(plan: &Plan) -> Vec<String> {
    let c = &plan.control;
    let discrete = plan
        .dimensions
        .iter()
        .any(|d| d.var_type != super::VarType::Numeric);
    let mut out = Vec::new();
    out.push(if c.noise {
        format!(
            "Seeds (D2): SPOT's seedFun defaults to NA (unseeded) and counts repetitions after transformFun, so a re-proposed transformed point restarts at seedFun; spotlang uses seed_fun = {} and gives the r-th evaluation of a configuration seed seed_fun + r - 1, counted in the tuning scale.",
            c.seed_fun
        )
    } else {
        format!(
            "Seeds (D2): SPOT does not seed a noise-free objective; spotlang evaluates every configuration with seed_fun = {}.",
            c.seed_fun
        )
    });
    if discrete {
        out.push("Rounding (D3): SPOT tests proposals for duplicates before rounding integer and factor coordinates; spotlang rounds (half to even) first, then tests.".into());
        out.push("Surrogate search (D4): SPOT searches integer and factor dimensions over [lower, upper], giving edge levels half the mass; spotlang widens those bounds by 0.5 on each side, then rounds and clamps the candidate.".into());
    }
    out.push(format!(
        "Failures (D5): SPOT stops on a failed evaluation unless imputation is configured; spotlang journals it as failed and imputes {}(y_ok) + {} sd(y_ok) for the model, recomputed every iteration.",
        match c.imputation.method {
            super::ImputeMethod::Max => "max",
            super::ImputeMethod::Mean => "mean",
        },
        fmt_num(c.imputation.penalty)
    ));
    if let Some(t) = c.max_time {
        out.push(format!(
            "Time limit (D6): max_time = {} minutes is measured from the start of the sequential phase and checked between iterations, as in SPOT.",
            fmt_num(t)
        ));
    }
    out.push("Results (D7): SPOT reports the best single evaluation; spotlang reports it and the best configuration by mean over its replicates (n, mean, sd), and validates the latter.".into());
    if let Some(v) = &plan.validation {
        out.push(format!(
            "Validation seeds (D8): replicate i of the tuned and of the default configuration both use seed {} + i (common random numbers), above every tuning seed.",
            v.seed_start
        ));
    }
    if c.model.target == super::Target::Ei {
        out.push("Expected improvement (D11): SPOT's closed form loses every digit where the model expects no improvement (z < -8) and is clamped to 0 further out; spotlang computes -log10(EI) in log space below z = -5, SPOT's values above.".into());
    }
    if !c.noise {
        out.push("Duplicates (D9): SPOT replaces a duplicate proposal by one uniform random point without testing it again; spotlang redraws (up to 100 times) until the point is new.".into());
    }
    refinements(plan, &mut out);
    out
}

/// The deviations of the default profile and of the refinements SPOT lacks, one sentence each.
fn refinements(plan: &Plan, out: &mut Vec<String>) {
    let c = &plan.control;
    let (m, o) = (&c.model, &c.optimizer);
    if m.kind == super::ModelKind::Gp {
        out.push(format!(
            "Surrogate: a Gaussian process (Matérn-5/2 ARD kernel on inputs scaled to [0, 1] by the box, standardized y, MAP hyperparameters, noise {}), searched by the optimizer and then by candidates plus projected local descents; SPOT's model is Kriging with a Gaussian kernel.",
            if c.noise { "fitted" } else { "fixed at a 1e-6 jitter" }
        ));
    }
    if c.profile == super::Profile::Default {
        out.push("Profile (default): the controls this spec does not set take spotlang's measured-best values, not SPOT's defaults (profile = \"spot\" restores SPOT's); each setting of this plan that differs from SPOT's defaults follows.".into());
        if c.design.size != 10 {
            out.push(format!(
                "Initial design: {} points; SPOT's default is 10.",
                c.design.size
            ));
        }
        if m.target != super::Target::Y {
            out.push("Infill criterion: expected improvement; SPOT's default target is the predicted mean y.".into());
        }
        if o.kind == super::OptimizerKind::De {
            out.push(format!(
                "Surrogate search: Differential Evolution with {} surrogate evaluations; SPOT's default is one LHD of 100 points.",
                o.fun_evals
            ));
        }
        if !c.noise && m.use_lambda && m.log10_lambda != (-6.0, 0.0) {
            out.push(format!(
                "Nugget: log10 lambda searched in [{}, {}], a tiny nugget that keeps the correlation matrix conditioned without smoothing noise-free data; SPOT searches [-6, 0].",
                fmt_num(m.log10_lambda.0),
                fmt_num(m.log10_lambda.1)
            ));
        }
        if c.noise && !m.reinterpolate {
            out.push("Re-interpolation: off, EI uses the noisy model as fitted; SPOT's default re-interpolates.".into());
        }
    }
    if o.polish > 0 {
        out.push(format!(
            "Polish (not in SPOT): the surrogate search's best point is refined by a Nelder-Mead simplex of {} surrogate evaluations.",
            o.polish
        ));
    }
    if m.escape > 0.0 {
        out.push(format!(
            "Escape (not in SPOT): when the best EI of a search falls below {} times the observed range of y, that basin is set aside and the next search looks outside it.",
            fmt_num(m.escape)
        ));
    }
    if m.exploit_last > 0 {
        out.push(format!(
            "Exploitation (not in SPOT): the iterations with at most {} evaluations of the budget left propose the model's predicted minimum instead of the infill criterion.",
            m.exploit_last
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINI: &str = r#"
[experiment]
name = "mini"
objective = "sphere"

[tunevars.x1]
type = "numeric"
lower = -5
upper = 5

[control]
profile = "spot"
fun_evals = 30
noise = true
replicates = 2
design = { size = "5 * dim", replicates = 2 }
"#;

    #[test]
    fn budget_breakdown() {
        let out = compile_str(MINI, Format::Toml);
        assert!(!out.has_errors(), "{:?}", out.diags);
        let p = out.plan.unwrap();
        assert_eq!(p.budget.initial_configs, 5);
        assert_eq!(p.budget.initial_evaluations, 10);
        assert_eq!(p.budget.sequential_evaluations, 20);
        assert_eq!(p.budget.max_iterations, 10);
        assert_eq!(p.control.optimizer.fun_evals, 100);
        assert_eq!(p.control.model.log10_theta, (-4.0, 2.0));
        assert!(p.validation.is_none());
    }
}
