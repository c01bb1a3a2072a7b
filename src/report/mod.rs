//! Tables, SVG plots and the HTML report of a run folder (issue 5).
//!
//! PLACEHOLDER: `write_all` does nothing yet; the signature is the contract `spotlang run`
//! and `spotlang report` code against.

use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("{0}")]
    Io(#[from] std::io::Error),
    #[error("{0}")]
    Invalid(String),
}

/// Derives everything a reader wants from `plan.json` and `journal.jsonl` of `run_dir` and
/// writes it: `results.csv`, `summary.json`, `report.txt`, `plots/*.svg`, `report.html`.
/// A pure function of the folder's plan and journal, so `spotlang report DIR` can redo it.
pub fn write_all(run_dir: &Path) -> Result<(), ReportError> {
    let _ = run_dir;
    Ok(())
}
