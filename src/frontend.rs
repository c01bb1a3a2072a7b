//! The front end: from a spec file to a [`Plan`], read → parse ([`crate::syntax`]) → check
//! ([`crate::check`]) → compile. It sits above all three, so none of them depends on another
//! through it; the plan it returns is plain data, and nothing downstream sees source text.
//!
//! [`load`] is what the CLI calls; [`load_str`] does the same for text in memory (tests, `fmt`).
//! [`compile`] is infallible: everything that could go wrong was reported by the checker.

#![warn(missing_docs)]

use crate::check::CheckedSpec;
use crate::diagnostic::{self as d, Diag};
use crate::plan::deviation::deviations;
use crate::plan::{Budget, PLAN_VERSION, Plan, Validation};
use crate::syntax::{Doc, Format};
use std::io::IsTerminal;
use std::path::Path;

/// The spec compiled under another budget (how a continuation is told from a change).
pub mod rebudget;

/// A spec that compiled.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The compiled plan, what the engine runs.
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
    /// The syntax tree, when the source parsed (`fmt` and the warm-start checks label into it).
    pub doc: Option<Doc>,
    /// The plan, when the source parsed and checked without errors.
    pub plan: Option<Plan>,
    /// Every diagnostic, errors and warnings, in the order the stages found them.
    pub diags: Vec<Diag>,
}

impl Outcome {
    /// Whether any diagnostic is an error (warnings alone still give a plan).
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

/// Builds the plan of a checked spec: the validation seeds, the budget
/// ([`Budget::of`]) and the deviations ([`crate::plan::deviation::deviations`]).
pub fn compile(spec: CheckedSpec) -> Plan {
    let c = &spec.control;
    let validation = spec.validation.map(|v| Validation {
        replicates: v.replicates,
        fixed: v.fixed,
        seed_start: c.seed_fun.saturating_add(c.fun_evals as u64),
        severity: v.severity,
    });
    let mut plan = Plan {
        version: PLAN_VERSION,
        experiment: spec.experiment,
        dimensions: spec.dimensions,
        fixed: spec.fixed,
        relative: spec.relative,
        control: spec.control,
        budget: Budget::default(),
        validation,
        deviations: Vec::new(),
    };
    plan.budget = Budget::of(&plan);
    plan.deviations = deviations(&plan);
    plan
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
