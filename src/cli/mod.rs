//! The command line: one subcommand per file, each with its own arguments and `run`.
//!
//! Exit codes are shared by every subcommand: 0 success (warnings allowed), 1 the input has
//! errors (a spec with diagnostics, a failed run), 2 usage or I/O problems.

pub mod check;
pub mod compare;
pub mod continuation;
pub mod diff;
pub mod eval;
pub mod explain;
pub mod fmt;
pub mod output;
pub mod plan;
pub mod report;
pub mod run;
pub mod sbatch;
pub mod schema;
pub mod validate;
pub mod warm;
pub mod worker;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Exit code: success.
pub const EXIT_OK: u8 = 0;
/// Exit code: the input has errors.
pub const EXIT_ERRORS: u8 = 1;
/// Exit code: usage or I/O problems.
pub const EXIT_USAGE: u8 = 2;

#[derive(Debug, Parser)]
#[command(
    name = "spotlang",
    version,
    long_version = crate::simd::long_version(),
    about = "SPOT-style tuning experiments from a declarative spec"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Parse and check spec files; print every diagnostic.
    Check(check::Args),
    /// Print the compiled plan of a spec.
    Plan(plan::Args),
    /// Run an experiment (tuning, then validation); resumes an existing run folder.
    Run(run::Args),
    /// Evaluate an objective once, by hand.
    Eval(eval::Args),
    /// Redraw tables, plots and the HTML report of a run folder.
    Report(report::Args),
    /// Run (or resume) the validation of a finished tuning run.
    Validate(validate::Args),
    /// The book's statistics (test, power, effect sizes, severity) on two samples.
    Compare(compare::Args),
    /// Canonical formatting, and conversion between TOML and `.spot`.
    Fmt(fmt::Args),
    /// JSON Schema of the TOML form, for editors.
    Schema(schema::Args),
    /// The long explanation of a diagnostic code.
    Explain(explain::Args),
    /// Serve a built-in objective over the JSON-lines worker protocol (docs/protocol.md).
    Worker(worker::Args),
    /// Print a ready `sbatch` script that runs a spec on a Slurm cluster (docs/cluster.md).
    Sbatch(sbatch::Args),
}

pub fn run(cli: Cli) -> ExitCode {
    match cli.command {
        Command::Check(a) => check::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Run(a) => run::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Report(a) => report::run(a),
        Command::Validate(a) => validate::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Fmt(a) => fmt::run(a),
        Command::Schema(a) => schema::run(a),
        Command::Explain(a) => explain::run(a),
        Command::Worker(a) => worker::run(a),
        Command::Sbatch(a) => sbatch::run(a),
    }
}
