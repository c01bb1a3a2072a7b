//! The validation phase (D7, D8): the best configuration by mean and the default
//! configuration, `replicates` times each, with the validation's fixed-variable overrides and
//! common random numbers (replicate i of both uses seed `seed_start + i`).
//!
//! Records go to the run's journal with phase `validate`, `config` "tuned" or "default", and
//! `eval` 2i (tuned) or 2i + 1 (default), so a resumed validation runs only what is missing
//! and the report can pair the two samples by replicate.

use super::AnalysisError;
use super::best::{BestMean, best_by_mean};
use crate::exec::{self, Task};
use crate::journal::{self, Phase, Record, Status};
use crate::objective::Objective;
use crate::plan::Plan;
use std::collections::BTreeMap;
use std::path::Path;

pub const TUNED: &str = "tuned";
pub const DEFAULT: &str = "default";

/// The two configurations a validation compares, in the tuning scale.
#[derive(Debug, Clone, PartialEq)]
pub struct Arms {
    pub tuned: BestMean,
    pub default_x: Vec<f64>,
}

/// Which configurations the validation of `plan` compares, given the tuning records.
pub fn arms(plan: &Plan, records: &[Record]) -> Result<Arms, AnalysisError> {
    let Some(mut default_x) = plan.default_x() else {
        let missing: Vec<&str> = plan
            .dimensions
            .iter()
            .filter(|d| d.default.is_none())
            .map(|d| d.name.as_str())
            .collect();
        return Err(AnalysisError::Invalid(format!(
            "validation compares the tuned configuration with the defaults, but {} {} no \
             default; give every tuned variable a `default`",
            missing.join(", "),
            if missing.len() == 1 { "has" } else { "have" }
        )));
    };
    plan.repair(&mut default_x);
    let tuned = best_by_mean(records).ok_or_else(|| {
        AnalysisError::Invalid(
            "the journal has no successful tuning evaluation, so there is no tuned \
             configuration to validate"
                .to_string(),
        )
    })?;
    Ok(Arms { tuned, default_x })
}

/// (config, x, seed) of validation evaluation `eval`.
fn slot(arms: &Arms, seed_start: u64, eval: usize) -> (&'static str, &[f64], u64) {
    let seed = seed_start + (eval / 2) as u64;
    if eval.is_multiple_of(2) {
        (TUNED, &arms.tuned.x, seed)
    } else {
        (DEFAULT, &arms.default_x, seed)
    }
}

/// Runs (or resumes) the validation of `run_dir`; a plan without a validation block has
/// nothing to validate.
pub fn validate(
    plan: &Plan,
    run_dir: &Path,
    objective: &dyn Objective,
    jobs: usize,
) -> Result<(), AnalysisError> {
    let Some(v) = &plan.validation else {
        return Ok(());
    };
    let path = run_dir.join("journal.jsonl");
    let records = journal::read(&path)?;
    let arms = arms(plan, &records)?;
    let done: BTreeMap<usize, &Record> = records
        .iter()
        .filter(|r| r.phase == Phase::Validate)
        .map(|r| (r.eval, r))
        .collect();
    for (&eval, r) in &done {
        let (config, x, seed) = slot(&arms, v.seed_start, eval);
        if eval >= 2 * v.replicates
            || r.config.as_deref() != Some(config)
            || r.x.as_slice() != x
            || r.seed != seed
        {
            return Err(AnalysisError::Invalid(format!(
                "{}: validation record {eval} ({}, seed {}) does not belong to this \
                 validation (expected {config}, x {:?}, seed {seed}); remove the validate \
                 records to redo the validation",
                path.display(),
                r.config.as_deref().unwrap_or("?"),
                r.seed,
                x
            )));
        }
    }
    let mut evals = Vec::new();
    let mut tasks = Vec::new();
    for eval in (0..2 * v.replicates).filter(|e| !done.contains_key(e)) {
        let (_, x, seed) = slot(&arms, v.seed_start, eval);
        let params = plan
            .params(x, Some(&v.fixed))
            .map_err(|e| AnalysisError::Invalid(format!("validation configuration: {e}")))?;
        evals.push(eval);
        tasks.push(Task { params, seed });
    }
    if tasks.is_empty() {
        return Ok(());
    }
    let mut writer = journal::Writer::open(&path)?;
    let mut failure: Option<std::io::Error> = None;
    exec::evaluate_all(objective, &tasks, jobs, |i, outcome| {
        let eval = evals[i];
        let (config, x, seed) = slot(&arms, v.seed_start, eval);
        let (y, status, error, info) = match &outcome.result {
            Ok(ev) => (Some(ev.y), Status::Ok, None, ev.info.clone()),
            Err(e) => (None, Status::Failed, Some(e.to_string()), None),
        };
        let record = Record {
            eval,
            phase: Phase::Validate,
            iteration: 0,
            config: Some(config.to_string()),
            x: x.to_vec(),
            params: tasks[i].params.clone(),
            seed,
            y,
            status,
            error,
            seconds: outcome.seconds,
            info,
        };
        match writer.append(&record) {
            Ok(()) => true,
            Err(e) => {
                failure = Some(e);
                false
            }
        }
    });
    match failure {
        Some(e) => Err(e.into()),
        None => Ok(writer.sync()?),
    }
}

/// The validation results of a journal, by replicate: `None` where the evaluation failed or
/// has not run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Samples {
    pub tuned: Vec<Option<f64>>,
    pub default: Vec<Option<f64>>,
    /// Replicates whose evaluation is in the journal, per arm.
    pub tuned_done: usize,
    pub default_done: usize,
}

impl Samples {
    pub fn from_records(records: &[Record]) -> Samples {
        let mut s = Samples::default();
        for r in records.iter().filter(|r| r.phase == Phase::Validate) {
            let i = r.eval / 2;
            let (arm, done) = if r.eval.is_multiple_of(2) {
                (&mut s.tuned, &mut s.tuned_done)
            } else {
                (&mut s.default, &mut s.default_done)
            };
            if arm.len() <= i {
                arm.resize(i + 1, None);
            }
            *done += 1;
            arm[i] = match (r.status, r.y) {
                (Status::Ok, Some(y)) if y.is_finite() => Some(y),
                _ => None,
            };
        }
        let n = s.tuned.len().max(s.default.len());
        s.tuned.resize(n, None);
        s.default.resize(n, None);
        s
    }

    pub fn is_empty(&self) -> bool {
        self.tuned_done + self.default_done == 0
    }

    /// Replicates where both arms succeeded, as (default, tuned) pairs.
    pub fn pairs(&self) -> (Vec<f64>, Vec<f64>) {
        self.default
            .iter()
            .zip(&self.tuned)
            .filter_map(|(d, t)| d.zip(*t))
            .unzip()
    }

    pub fn ok(arm: &[Option<f64>]) -> Vec<f64> {
        arm.iter().flatten().copied().collect()
    }

    pub fn failed(arm: &[Option<f64>], done: usize) -> usize {
        done - arm.iter().flatten().count()
    }
}
