//! `spotlang run SPEC [--out DIR] [--jobs N] [--seed N] [--seed-fun N]`.
//!
//! Tuning, then validation (when the spec has a `[validation]`), then the report, all in one
//! run folder. Running into a folder that already holds this experiment resumes it: finished
//! evaluations are taken from its journal and the result equals an uninterrupted run.
//!
//! `--seed` overrides `control.seed_spot` (the tuner's stream) and `--seed-fun` overrides
//! `control.seed_fun` (the objective's seeds); the validation seeds move with `--seed-fun` by
//! the same amount, so they stay above every tuning seed (D8). Both overrides are part of the
//! plan written to `plan.json`, so resuming with other seeds is refused like any other change.
//! `--jobs` is not: it never changes a result.

use super::{EXIT_ERRORS, EXIT_OK, EXIT_USAGE};

/// Exit code of a run stopped by Ctrl-C (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: u8 = 130;
use crate::engine::{self, Options, progress};
use crate::objective::{self, Context};
use crate::plan::Plan;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The spec file (`.toml` or `.spot`).
    pub spec: PathBuf,
    /// Run folder; default `runs/<experiment name>`. An existing folder of the same
    /// experiment is resumed.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Parallel evaluations (default: `control.jobs`, else 1). Results do not depend on it.
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Overrides `control.seed_spot`, the seed of the tuner (0 to 2^63 - 1, as in a spec).
    #[arg(long, value_parser = clap::value_parser!(u64).range(..=i64::MAX as u64))]
    pub seed: Option<u64>,
    /// Overrides `control.seed_fun`, the base seed of the objective's evaluations (0 to
    /// 2^63 - 1, as in a spec).
    #[arg(long, value_parser = clap::value_parser!(u64).range(..=i64::MAX as u64))]
    pub seed_fun: Option<u64>,
    /// Nothing but errors and warnings: no progress, no summary (the report is in the run
    /// folder; the exit status says how the run ended).
    #[arg(long, short)]
    pub quiet: bool,
    /// Where evaluations run: `local` or `slurm` (overrides `control.executor.type`; see
    /// docs/cluster.md). Results do not depend on it.
    #[arg(long, value_parser = crate::executor::ExecutorKind::NAMES.to_vec())]
    pub executor: Option<String>,
}

/// Why a run stopped early, with the exit code it maps to.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{0}")]
    Usage(String),
    #[error("{0}")]
    Failed(String),
}

impl RunError {
    fn code(&self) -> u8 {
        match self {
            RunError::Usage(_) => EXIT_USAGE,
            RunError::Failed(_) => EXIT_ERRORS,
        }
    }
}

/// Applies the command-line seed overrides to a compiled plan.
pub fn apply_seeds(plan: &mut Plan, seed: Option<u64>, seed_fun: Option<u64>) {
    if let Some(s) = seed {
        plan.control.seed_spot = s;
    }
    if let Some(s) = seed_fun {
        let old = plan.control.seed_fun;
        plan.control.seed_fun = s;
        if let Some(v) = &mut plan.validation {
            v.seed_start = v.seed_start.wrapping_sub(old).wrapping_add(s);
        }
    }
    // The deviations quote the seeds: they follow the overrides.
    plan.deviations = crate::plan::deviation::deviations(plan);
}

/// Everything `spotlang run` does after the spec compiled: prepare the folder, tune,
/// validate, report. `source` is the spec text and its extension, copied into a new folder.
pub fn execute(
    plan: &Plan,
    source: Option<(&str, &str)>,
    spec_dir: &Path,
    dir: &Path,
    jobs: usize,
    progress: Box<dyn progress::Progress>,
) -> Result<engine::Outcome, RunError> {
    let quiet = progress.is_quiet();
    // Held until the run is reported: no second process writes this folder meanwhile.
    let _lock = engine::run_dir::lock(dir).map_err(|e| RunError::Failed(e.to_string()))?;
    // Only the budget raised: recorded, and the run goes on from its journal.
    match super::continuation::raise_if_budget_only(dir, plan, source) {
        Ok(Some(note)) => eprintln!("{note}"),
        Ok(None) => {}
        Err(e) => return Err(RunError::Failed(e.to_string())),
    }
    let prepared = engine::run_dir::prepare(dir, plan, source).map_err(|e| match e {
        engine::RunDirError::Io { .. } => RunError::Usage(e.to_string()),
        _ => RunError::Failed(e.to_string()),
    })?;
    if prepared == engine::Prepared::Resumed && !quiet {
        eprintln!("spotlang: resuming {}", dir.display());
    }
    // A warm start is copied into a new folder once; later its journal is the source.
    if !plan.control.warm_start.is_empty() && super::warm::pending(dir) {
        let (src, ext) = source.unwrap_or(("", "toml"));
        let format = crate::syntax::Format::from_path(Path::new(&format!("spec.{ext}")));
        let resolved = super::warm::resolve(plan, spec_dir, src, format);
        if resolved.has_errors() {
            let text = super::warm::render(&resolved, &format!("spec.{ext}"), src);
            return Err(RunError::Failed(text.unwrap_or_default()));
        }
        let n = super::warm::write(dir, &resolved).map_err(RunError::Usage)?;
        eprintln!("spotlang: warm start with {n} earlier evaluations (not counted in the budget)");
    }
    if plan.experiment.command.is_some() {
        // `spotlang validate DIR` resolves the program from here, whatever folder it runs in.
        super::validate::write_origin(dir, spec_dir).map_err(|e| {
            RunError::Usage(format!(
                "{}: {e}",
                dir.join(super::validate::ORIGIN_FILE).display()
            ))
        })?;
    }
    let ctx = Context {
        spec_dir: spec_dir.to_path_buf(),
        log_dir: Some(dir.join(engine::run_dir::LOGS_DIR)),
        jobs,
    };
    let objective = objective::build(plan, &ctx).map_err(|e| RunError::Failed(e.to_string()))?;
    // The defaults' validation replicates are fixed already: they fill the worker slots the
    // tuning batches leave idle (their outcomes are journalled by the validation below).
    let fill = match jobs {
        0 | 1 => None,
        _ => crate::analysis::validation::default_fill(plan, dir).map(std::sync::Arc::new),
    };
    let opts = Options {
        jobs,
        stop_after: None,
        progress,
        fill: fill.clone(),
    };
    let outcome = match engine::tune(plan, dir, objective.as_ref(), opts) {
        Ok(o) => o,
        Err(e @ engine::EngineError::Journal { .. }) => return Err(RunError::Usage(e.to_string())),
        Err(e @ engine::EngineError::Failing { .. }) => {
            // What was journalled is still worth a report (every failure with its reason).
            let _ = crate::report::write_all(dir);
            return Err(RunError::Failed(e.to_string()));
        }
        Err(e) => return Err(RunError::Failed(e.to_string())),
    };
    // An interrupted tuning is not validated: its best is not the run's result yet.
    let validation = match (&plan.validation, outcome.termination) {
        (Some(_), Some(_)) => {
            let mut show = super::validate::progress_printer(quiet);
            crate::analysis::validation::validate_filled(
                plan,
                dir,
                objective.as_ref(),
                jobs,
                &mut show,
                fill.as_deref(),
            )
            .map_err(|e| RunError::Failed(format!("validation: {e}")))
            .inspect(|s| {
                if !quiet && s.early > 0 {
                    eprintln!(
                        "validation: {} of the defaults' evaluations had run early, on worker \
                         slots the tuning left idle",
                        s.early
                    );
                }
            })
            .and_then(|s| match s.failed {
                0 => Ok(()),
                n => Err(RunError::Failed(format!(
                    "validation: {n} of {} evaluations failed (reasons in results.csv); \
                     `spotlang validate {}` runs them again",
                    s.ran,
                    dir.display()
                ))),
            })
        }
        _ => Ok(()),
    };
    // A failed validation still gets the report of the tuning it follows.
    crate::report::write_all(dir).map_err(|e| RunError::Failed(format!("report: {e}")))?;
    validation?;
    Ok(outcome)
}

/// A value for reading: numbers to six significant digits (full precision stays in the
/// journal, `results.csv` and `summary.json`).
pub fn short_value(v: &crate::value::Value) -> String {
    match v {
        crate::value::Value::Num(x) => short(*x),
        other => other.to_string(),
    }
}

pub use crate::engine::progress::short;

use super::validate::natural;

/// Ctrl-C: the first asks the run to stop after the running evaluations (the state then says
/// `interrupted`), the second stops at once.
#[cfg(unix)]
fn catch_interrupt() {
    extern "C" fn on_sigint(_: libc::c_int) {
        if progress::interrupted() {
            // SAFETY: `_exit` is async-signal-safe.
            unsafe { libc::_exit(130) };
        }
        progress::interrupt();
        let msg = b"\nspotlang: interrupted; finishing the running evaluations (Ctrl-C again to stop at once)\n";
        // SAFETY: `write` is async-signal-safe; the buffer is a static byte string.
        unsafe {
            libc::write(2, msg.as_ptr().cast(), msg.len());
        }
    }
    let handler: extern "C" fn(libc::c_int) = on_sigint;
    // SAFETY: installs a handler that only touches an atomic and calls async-signal-safe
    // functions.
    unsafe {
        libc::signal(libc::SIGINT, handler as libc::sighandler_t);
    }
}

#[cfg(not(unix))]
fn catch_interrupt() {}

/// The default run folder of an experiment: `runs/<name>`, with path separators and other
/// characters that do not belong in a folder name replaced.
pub fn default_dir(plan: &Plan) -> PathBuf {
    let name: String = plan
        .experiment
        .name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    let name = if name.is_empty() || name.chars().all(|c| c == '.') {
        "experiment".to_string()
    } else {
        name
    };
    Path::new("runs").join(name)
}

pub fn run(args: Args) -> ExitCode {
    let loaded = match crate::frontend::load(&args.spec) {
        Ok(l) => l,
        Err(f) => {
            eprintln!("{}", f.rendered);
            return ExitCode::from(if f.io { EXIT_USAGE } else { EXIT_ERRORS });
        }
    };
    if !loaded.warnings.is_empty() {
        eprintln!("{}", loaded.warnings);
    }
    let mut plan = loaded.plan;
    apply_seeds(&mut plan, args.seed, args.seed_fun);
    if args.jobs == Some(0) {
        eprintln!("spotlang run: --jobs must be at least 1");
        return ExitCode::from(EXIT_USAGE);
    }
    if let Some(k) = args
        .executor
        .as_deref()
        .and_then(crate::executor::ExecutorKind::parse)
    {
        plan.control.executor.kind = k;
    }
    let jobs = args
        .jobs
        .or(plan.control.executor.workers)
        .or(plan.control.jobs)
        .unwrap_or(1)
        .max(1);
    let dir = args.out.clone().unwrap_or_else(|| default_dir(&plan));
    let ext = match args.spec.extension().and_then(|e| e.to_str()) {
        Some("spot") => "spot",
        _ => "toml",
    };
    let spec_dir = super::check::spec_folder(&args.spec);
    // A program that cannot start is refused before any run folder is made.
    if let Some(rendered) = super::check::render_command_problem(&plan, &args.spec, &loaded.source)
    {
        eprint!("{rendered}");
        return ExitCode::from(EXIT_ERRORS);
    }
    // The warm start's sources, checked before a folder is made (a folder that has copied
    // them no longer needs them).
    if !plan.control.warm_start.is_empty() && super::warm::pending(&dir) {
        let format = crate::syntax::Format::from_path(&args.spec);
        let resolved = super::warm::resolve(&plan, &spec_dir, &loaded.source, format);
        let name = args.spec.display().to_string();
        if let Some(text) = super::warm::render(&resolved, &name, &loaded.source) {
            eprint!("{text}");
        }
        if resolved.has_errors() {
            return ExitCode::from(EXIT_ERRORS);
        }
    }
    catch_interrupt();
    let progress: Box<dyn progress::Progress> = if args.quiet {
        Box::new(progress::Quiet)
    } else {
        progress::for_stderr(plan.control.fun_evals)
    };
    match execute(
        &plan,
        Some((&loaded.source, ext)),
        &spec_dir,
        &dir,
        jobs,
        progress,
    ) {
        Ok(out) if out.termination.is_none() || progress::interrupted() => {
            let when = if out.termination.is_none() {
                format!(
                    "after {} of {} tuning evaluations; {} says `interrupted`",
                    out.evaluations,
                    plan.control.fun_evals,
                    dir.join(engine::run_dir::STATE_FILE).display()
                )
            } else {
                "during the validation".to_string()
            };
            eprintln!(
                "spotlang run: interrupted {when}. Resume with: spotlang run {} --out {}",
                args.spec.display(),
                dir.display()
            );
            ExitCode::from(EXIT_INTERRUPTED)
        }
        Ok(_) if args.quiet => ExitCode::from(EXIT_OK),
        Ok(out) => {
            let reason = out
                .termination
                .map_or("interrupted", engine::Termination::describe);
            // One summary: the report (tuning result, validation tables, deviations; written
            // by `report::write_all` just before), then where it is and how tuning ended.
            if let Ok(text) = std::fs::read_to_string(dir.join("report.txt")) {
                println!("{}", text.trim_end());
                println!();
            }
            println!("run folder: {}", dir.display());
            println!(
                "evaluations: {} ({} iterations, {reason})",
                out.evaluations, out.iterations
            );
            for e in &out.escapes {
                println!(
                    "basin set aside after {} evaluations (model.escape): best {} at {}",
                    e.evaluations,
                    short(e.best),
                    natural(&plan, e.zone.center())
                );
            }
            ExitCode::from(EXIT_OK)
        }
        Err(e) => {
            eprintln!("spotlang run: {e}");
            ExitCode::from(e.code())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_overrides_move_validation_seeds() {
        let mut p = engine::box_plan("sphere", &[0.0], &[1.0], 10);
        p.validation = Some(crate::plan::Validation {
            replicates: 3,
            fixed: Default::default(),
            seed_start: 11,
            severity: crate::plan::Severity {
                alpha: 0.05,
                beta: 0.2,
                delta: None,
            },
        });
        apply_seeds(&mut p, Some(7), Some(100));
        assert_eq!(p.control.seed_spot, 7);
        assert_eq!(p.control.seed_fun, 100);
        assert_eq!(p.validation.as_ref().map(|v| v.seed_start), Some(110));
        assert!(
            p.deviations.iter().any(|d| d.contains("seed_fun = 100")),
            "{:?}",
            p.deviations
        );
        assert!(p.deviations.iter().any(|d| d.contains("seed 110 + i")));
    }

    #[test]
    fn default_dir_is_a_safe_name() {
        let mut p = engine::box_plan("sphere", &[0.0], &[1.0], 10);
        p.experiment.name = "../a b/c".into();
        assert_eq!(default_dir(&p), Path::new("runs").join(".._a_b_c"));
        p.experiment.name = "..".into();
        assert_eq!(default_dir(&p), Path::new("runs").join("experiment"));
    }
}
