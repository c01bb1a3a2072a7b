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

/// The evaluations of the validation's default arm, fixed before tuning starts (the default
/// configuration, seeds `seed_start + i`), that `run_dir`'s journal does not hold yet, as a
/// [`exec::Fill`] for the tuning loop's idle worker slots ([`validate_filled`] then uses
/// their outcomes instead of running them again). `None` when there is nothing to fill.
pub fn default_fill(plan: &Plan, run_dir: &Path) -> Option<exec::Fill> {
    let v = plan.validation.as_ref()?;
    let mut x = plan.default_x()?;
    plan.repair(&mut x);
    let path = run_dir.join("journal.jsonl");
    let records = if path.exists() {
        journal::read(&path).ok()?
    } else {
        Vec::new()
    };
    let params = plan.params(&x, Some(&v.fixed)).ok()?;
    let tasks: Vec<(usize, Task)> = (0..v.replicates)
        .map(|i| (2 * i + 1, v.seed_start + i as u64))
        .filter(|&(eval, seed)| {
            !records.iter().any(|r| {
                r.phase == Phase::Validate
                    && r.eval == eval
                    && r.status == Status::Ok
                    && r.seed == seed
                    && r.x == x
            })
        })
        .map(|(eval, seed)| {
            (
                eval,
                Task {
                    params: params.clone(),
                    seed,
                },
            )
        })
        .collect();
    (!tasks.is_empty()).then(|| exec::Fill::new(tasks))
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
    let tuned = best_by_mean(records, &plan.control).ok_or_else(|| {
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

/// What one validation session did, for the user to read.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Session {
    /// The configurations compared (`None` when the plan has no validation block).
    pub arms: Option<Arms>,
    /// Evaluations of an earlier tuned configuration, left aside because tuning went on and
    /// found another best by mean (the default's evaluations are kept: same point, same seeds).
    pub superseded: usize,
    /// Failed evaluations of an earlier session, run again.
    pub retried: usize,
    /// Evaluations run in this session, and how many of them failed.
    pub ran: usize,
    /// Of those, how many had run early, on worker slots the tuning left idle.
    pub early: usize,
    pub failed: usize,
    /// Evaluations of the validation in all (2 × replicates).
    pub total: usize,
}

/// Runs (or resumes) the validation of `run_dir`; a plan without a validation block has
/// nothing to validate.
///
/// A failed evaluation of an earlier session is run again (it may have failed for a reason
/// since fixed, such as a program started from the wrong folder); the new record follows the
/// old one in the journal and replaces it. When tuning went on after a validation and the best
/// configuration by mean changed, the tuned arm's old records are superseded and its
/// replicates run again for the new configuration.
pub fn validate(
    plan: &Plan,
    run_dir: &Path,
    objective: &dyn Objective,
    jobs: usize,
) -> Result<Session, AnalysisError> {
    validate_with(plan, run_dir, objective, jobs, &mut |_, _, _| {})
}

/// [`validate`], calling `progress(done, total, failure)` after each evaluation of this
/// session (`done` counts the journal's earlier ones too).
pub fn validate_with(
    plan: &Plan,
    run_dir: &Path,
    objective: &dyn Objective,
    jobs: usize,
    progress: &mut dyn FnMut(usize, usize, Option<&str>),
) -> Result<Session, AnalysisError> {
    validate_filled(plan, run_dir, objective, jobs, progress, None)
}

/// [`validate_with`], taking the outcomes of evaluations that already ran on idle slots
/// during tuning from `fill` ([`default_fill`]): an outcome whose task (parameters and seed)
/// is the one this validation would run is journalled as if it had just run (first, in
/// evaluation order); the rest run as usual.
pub fn validate_filled(
    plan: &Plan,
    run_dir: &Path,
    objective: &dyn Objective,
    jobs: usize,
    progress: &mut dyn FnMut(usize, usize, Option<&str>),
    fill: Option<&exec::Fill>,
) -> Result<Session, AnalysisError> {
    let Some(v) = &plan.validation else {
        return Ok(Session::default());
    };
    let path = run_dir.join("journal.jsonl");
    let records = journal::read(&path)?;
    let arms = arms(plan, &records)?;
    let mut session = Session {
        total: 2 * v.replicates,
        ..Session::default()
    };
    // The last record of each evaluation counts (the journal is sorted stably by eval).
    let mut done: BTreeMap<usize, &Record> = BTreeMap::new();
    for r in records.iter().filter(|r| r.phase == Phase::Validate) {
        let (config, x, seed) = slot(&arms, v.seed_start, r.eval);
        if r.eval < 2 * v.replicates
            && config == TUNED
            && r.config.as_deref() == Some(TUNED)
            && r.seed == seed
            && r.x.as_slice() != x
        {
            session.superseded += 1;
            continue;
        }
        done.insert(r.eval, r);
    }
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
    session.retried = done.values().filter(|r| r.status == Status::Failed).count();
    done.retain(|_, r| r.status == Status::Ok);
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
    session.arms = Some(arms.clone());
    if tasks.is_empty() {
        return Ok(session);
    }
    let mut early: BTreeMap<usize, exec::Outcome> = BTreeMap::new();
    for (key, task, outcome) in fill.map(exec::Fill::take_done).unwrap_or_default() {
        if let Some(i) = evals.iter().position(|&e| e == key)
            && tasks[i] == task
        {
            early.insert(i, outcome);
        }
    }
    let mut writer = journal::Writer::open(&path)?;
    let mut failure: Option<std::io::Error> = None;
    let before = done.len();
    let mut handle = |i: usize, outcome: &exec::Outcome| {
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
            Ok(()) => {
                session.ran += 1;
                session.failed += usize::from(record.error.is_some());
                progress(before + session.ran, session.total, record.error.as_deref());
                // Ctrl-C in `spotlang run`: what runs finishes and is kept, nothing new starts.
                !crate::engine::progress::interrupted()
            }
            Err(e) => {
                failure = Some(e);
                false
            }
        }
    };
    let mut go_on = true;
    let n_early = early.len();
    for (&i, outcome) in &early {
        go_on = handle(i, outcome);
        if !go_on {
            break;
        }
    }
    if go_on {
        let rest: Vec<usize> = (0..tasks.len())
            .filter(|i| !early.contains_key(i))
            .collect();
        let rest_tasks: Vec<Task> = rest.iter().map(|&i| tasks[i].clone()).collect();
        exec::evaluate_all(objective, &rest_tasks, jobs, |j, outcome| {
            handle(rest[j], outcome)
        });
    }
    match failure {
        Some(e) => Err(e.into()),
        None => {
            writer.sync()?;
            session.early = n_early.min(session.ran);
            Ok(session)
        }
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
    /// The samples of the validation of the current best configuration by mean: tuned
    /// records of an earlier best (tuning went on after a validation) are left out, and of
    /// an evaluation run more than once the last record counts.
    pub fn from_records(records: &[Record], control: &crate::plan::Control) -> Samples {
        let mut s = Samples::default();
        let current = best_by_mean(records, control).map(|b| b.x);
        let mut last: BTreeMap<usize, &Record> = BTreeMap::new();
        for r in records.iter().filter(|r| r.phase == Phase::Validate) {
            let stale = r.eval.is_multiple_of(2)
                && current
                    .as_ref()
                    .is_some_and(|x| x.as_slice() != r.x.as_slice());
            if !stale {
                last.insert(r.eval, r);
            }
        }
        for r in last.into_values() {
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
