//! After tuning: best configuration, validation runs, the book's statistics (issue 5).
//!
//! PLACEHOLDER: `validate` does nothing yet; the signature is the contract `spotlang run`
//! codes against.

use crate::objective::Objective;
use crate::plan::Plan;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    #[error("{0}")]
    Io(#[from] std::io::Error),
    #[error("{0}")]
    Invalid(String),
}

/// Runs (or resumes) the validation phase of the run folder `run_dir`: the best configuration
/// by mean over its replicates and the default configuration, `replicates` times each, with
/// the validation's fixed-variable overrides and paired seeds, appended to the run's journal.
pub fn validate(
    plan: &Plan,
    run_dir: &Path,
    objective: &dyn Objective,
    jobs: usize,
) -> Result<(), AnalysisError> {
    let _ = (plan, run_dir, objective, jobs);
    Ok(())
}
