//! `spotlang report`: redraws the tables, plots and HTML report of a run folder.

use std::path::PathBuf;
use std::process::ExitCode;

/// Rewrite results.csv, summary.json, report.txt, plots/*.svg and report.html of a run folder
/// from its plan.json and journal.jsonl, and print the text report.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The run folder.
    pub dir: PathBuf,
}

pub fn run(args: Args) -> ExitCode {
    if let Err(e) = crate::report::write_all(&args.dir) {
        eprintln!("spotlang report: {e}");
        return ExitCode::from(super::EXIT_USAGE);
    }
    match std::fs::read_to_string(args.dir.join("report.txt")) {
        Ok(text) => print!("{text}"),
        Err(e) => {
            eprintln!("spotlang report: {e}");
            return ExitCode::from(super::EXIT_USAGE);
        }
    }
    eprintln!("wrote {}", args.dir.join("report.html").display());
    ExitCode::from(super::EXIT_OK)
}
