//! `spotlang validate`: runs (or resumes) the validation of a finished tuning run.

use crate::objective::{self, Context};
use std::path::PathBuf;
use std::process::ExitCode;

/// Evaluate the best configuration by mean and the default configuration `replicates` times
/// each (the plan's validation block), append the results to the journal, and rewrite the
/// report. Records already in the journal are not run again.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The run folder (with plan.json and journal.jsonl).
    pub dir: PathBuf,
    /// Parallel evaluations (default: the plan's `jobs`, else 1).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Folder that relative paths of a `command` objective are resolved against (the spec
    /// file's folder); default: the current directory.
    #[arg(long)]
    pub spec_dir: Option<PathBuf>,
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
    let _ = std::fs::create_dir_all(args.dir.join("logs"));
    let jobs = args.jobs.or(plan.control.jobs).unwrap_or(1).max(1);
    let ctx = Context {
        spec_dir: args.spec_dir.unwrap_or_else(|| PathBuf::from(".")),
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
    if let Err(e) = crate::analysis::validate(&plan, &args.dir, objective.as_ref(), jobs) {
        eprintln!("spotlang validate: {e}");
        return ExitCode::from(super::EXIT_ERRORS);
    }
    if let Err(e) = crate::report::write_all(&args.dir) {
        eprintln!("spotlang validate: {e}");
        return ExitCode::from(super::EXIT_USAGE);
    }
    match std::fs::read_to_string(args.dir.join("report.txt")) {
        Ok(text) => print!("{text}"),
        Err(e) => eprintln!("spotlang validate: {e}"),
    }
    ExitCode::from(super::EXIT_OK)
}
