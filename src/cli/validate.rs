//! `spotlang validate`: runs (or resumes) the validation of a tuning run.
//!
//! It says what it validates (the best configuration by mean, and whether tuning had
//! finished), runs what the journal does not hold yet (failed evaluations again), and exits
//! 1 when an evaluation of this session failed. A `command` objective's relative paths are
//! resolved against the spec's folder, which `spotlang run` notes in the run folder
//! ([`ORIGIN_FILE`]), so `validate` works from any folder.

use crate::engine::run_dir::{RunStatus, State};
use crate::objective::{self, Context};
use crate::plan::Plan;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Where `spotlang run` notes the spec's folder (absolute) for a `command` objective.
pub const ORIGIN_FILE: &str = "origin.json";

#[derive(serde::Serialize, serde::Deserialize)]
struct Origin {
    spec_dir: PathBuf,
}

/// Notes the spec's folder in a run folder, for a later `spotlang validate`.
pub fn write_origin(dir: &Path, spec_dir: &Path) -> std::io::Result<()> {
    let abs = std::path::absolute(spec_dir)?;
    let text =
        serde_json::to_string_pretty(&Origin { spec_dir: abs }).map_err(std::io::Error::other)?;
    std::fs::write(dir.join(ORIGIN_FILE), text + "\n")
}

/// The spec's folder noted by [`write_origin`], if any.
pub fn read_origin(dir: &Path) -> Option<PathBuf> {
    let text = std::fs::read_to_string(dir.join(ORIGIN_FILE)).ok()?;
    serde_json::from_str::<Origin>(&text)
        .ok()
        .map(|o| o.spec_dir)
}

/// Evaluate the best configuration by mean and the default configuration `replicates` times
/// each (the plan's validation block), append the results to the journal, and rewrite the
/// report. Records already in the journal are not run again, failed ones are.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The run folder (with plan.json and journal.jsonl).
    pub dir: PathBuf,
    /// Parallel evaluations (default: the plan's `jobs`, else 1).
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Folder that relative paths of a `command` objective are resolved against; default:
    /// the spec's folder as `spotlang run` noted it, else the current folder.
    #[arg(long)]
    pub spec_dir: Option<PathBuf>,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The tuned variables of a tuning-scale point, natural scale, as `name = value` pairs.
pub fn natural(plan: &Plan, x: &[f64]) -> String {
    plan.dimensions
        .iter()
        .zip(x)
        .map(|(d, v)| format!("{} = {}", d.name, super::run::short_value(&d.decode(*v))))
        .collect::<Vec<_>>()
        .join(", ")
}

/// One line per validation evaluation on stderr (a rewritten line on a terminal).
pub fn progress_printer(quiet: bool) -> impl FnMut(usize, usize, Option<&str>) {
    let terminal = std::io::stderr().is_terminal();
    move |done, total, failure| {
        if quiet {
            return;
        }
        match failure {
            Some(why) => eprintln!(
                "{}spotlang: validation {done}/{total} failed: {why}",
                if terminal { "\r\x1b[2K" } else { "" }
            ),
            None if terminal => {
                eprint!("\r\x1b[2Kspotlang: validation {done}/{total}");
                if done == total {
                    eprintln!();
                }
            }
            None => eprintln!("spotlang: validation {done}/{total}"),
        }
    }
}

pub fn run(args: Args) -> ExitCode {
    let (plan, _) = match crate::report::load(&args.dir) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("spotlang validate: {e}");
            return ExitCode::from(super::EXIT_USAGE);
        }
    };
    if plan.validation.is_none() {
        eprintln!(
            "spotlang validate: the plan in {} has no validation block; add `[validation]` \
             (TOML) or `validate {{ … }}` (.spot) to the spec",
            args.dir.display()
        );
        return ExitCode::from(super::EXIT_ERRORS);
    }
    if args.jobs == Some(0) {
        eprintln!("spotlang validate: --jobs must be at least 1");
        return ExitCode::from(super::EXIT_USAGE);
    }
    let _ = std::fs::create_dir_all(args.dir.join("logs"));
    let jobs = args.jobs.or(plan.control.jobs).unwrap_or(1).max(1);
    let spec_dir = args
        .spec_dir
        .or_else(|| read_origin(&args.dir))
        .unwrap_or_else(|| PathBuf::from("."));
    let ctx = Context {
        spec_dir,
        log_dir: Some(args.dir.join("logs")),
        jobs,
    };
    let objective = match objective::build(&plan, &ctx) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("spotlang validate: {e}");
            return ExitCode::from(super::EXIT_ERRORS);
        }
    };
    if let Ok(Some(state)) = State::read(&args.dir)
        && state.status != RunStatus::Finished
    {
        eprintln!(
            "spotlang validate: tuning has not finished ({} of {} evaluations); validating \
             the best configuration so far. Resume it with `spotlang run SPEC --out {}`; the \
             validation then follows the best configuration it ends with.",
            state.evaluations,
            plan.control.fun_evals,
            args.dir.display()
        );
    }
    let mut progress = progress_printer(args.quiet);
    let session = match crate::analysis::validation::validate_with(
        &plan,
        &args.dir,
        objective.as_ref(),
        jobs,
        &mut progress,
    ) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("spotlang validate: {e}");
            return ExitCode::from(super::EXIT_ERRORS);
        }
    };
    describe(&plan, &session);
    if let Err(e) = crate::report::write_all(&args.dir) {
        eprintln!("spotlang validate: {e}");
        return ExitCode::from(super::EXIT_USAGE);
    }
    match std::fs::read_to_string(args.dir.join("report.txt")) {
        Ok(text) => print!("{text}"),
        Err(e) => eprintln!("spotlang validate: {e}"),
    }
    if session.failed > 0 {
        eprintln!(
            "spotlang validate: {} of {} validation evaluations failed (reasons in \
             results.csv); run `spotlang validate {}` again to retry them",
            session.failed,
            session.ran,
            args.dir.display()
        );
        return ExitCode::from(super::EXIT_ERRORS);
    }
    ExitCode::from(super::EXIT_OK)
}

/// What a validation session compared and did, on stderr.
pub fn describe(plan: &Plan, s: &crate::analysis::validation::Session) {
    if let Some(a) = &s.arms {
        eprintln!(
            "spotlang validate: tuned configuration (best by mean, n = {}, mean {}): {}",
            a.tuned.n,
            super::run::short(a.tuned.mean),
            natural(plan, &a.tuned.x)
        );
    }
    if s.superseded > 0 {
        eprintln!(
            "spotlang validate: tuning found a new best since the last validation; {} \
             evaluations of the earlier one are left aside and the tuned arm is run again",
            s.superseded
        );
    }
    if s.retried > 0 {
        eprintln!(
            "spotlang validate: {} failed evaluations of an earlier session run again",
            s.retried
        );
    }
}
