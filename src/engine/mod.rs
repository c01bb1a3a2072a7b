//! The SPOT loop over a plan: design, evaluate, fit, infill, repeat.
//!
//! [`tune`] follows SPOT's `spot` → `spotLoop` (SPOT's R sources) with the fixes listed as deviations in `docs/engine.md`:
//!
//! 1. One ChaCha8 generator seeded with `seed_spot` drives every decision of the tuner
//!    (design, likelihood DE, infill DE, duplicate replacement); objectives never touch it.
//! 2. The initial design (the defaults first when `include_defaults`) is stacked block-wise
//!    `design.replicates` times and truncated to the budget.
//! 3. While `count < fun_evals` (and `max_time` is not reached, D6): fit Kriging on all rows
//!    with failures imputed (D5), search the infill criterion over the widened box (D4),
//!    repair, handle duplicates (noise off: replaced, D9; noise on: a re-proposed point is
//!    evaluated once more, a new one `replicates` times), truncate the batch to the budget
//!    keeping the new points first, evaluate.
//! 4. The r-th evaluation of a configuration gets seed `seed_fun + r − 1`, counted over the
//!    archive and the batch in the tuning scale (D2); with noise off every seed is `seed_fun`.
//!
//! **Resume by replay.** Every evaluation is journalled (and flushed) as soon as it finishes.
//! A rerun into the same folder runs the same loop from the start, but every evaluation the
//! journal already holds is taken from it instead of calling the objective. Because the
//! tuner's generator is touched only by the tuner, re-running its decisions against the same
//! results brings it to the same state, so the resumed run proposes exactly what the
//! uninterrupted one did; the journal then differs only in `seconds` and line order. The
//! journalled `x` and `seed` of each replayed evaluation are checked against the replay.
//!
//! **More budget, warm starts.** A folder whose budget was raised replays each decision with
//! the plan in force at that archive size ([`continuation::Stages`]); warm-start records
//! (journal phase `warm`, [`warm_start`]) head the archive outside the budget and take the
//! place of as many design points.

#![warn(missing_docs)]

mod archive;
mod box_plan;
pub mod continuation;
mod infill;
pub mod progress;
pub mod run_dir;
pub mod warm_start;

pub use archive::{Archive, BestMean, MeanRank, by_mean};
pub use box_plan::{box_plan, refresh_budget};
pub use infill::{ESCAPE_CORRELATION, Escaped, Zone};
pub use run_dir::{Prepared, RunDirError, RunStatus, SetAside, State, Termination};

use crate::design;
use crate::exec::{self, Outcome as ExecOutcome, Task};
use crate::journal::{self, Phase, Record, Status};
use crate::objective::{EvalError, Objective};
use crate::plan::{DesignKind, Plan};
use crate::value::Params;
use progress::{Progress, Quiet, Update};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;
use std::path::Path;
use std::time::Instant;

/// How to run the loop (nothing here changes a result).
pub struct Options {
    /// Parallel evaluations (at least 1).
    pub jobs: usize,
    /// Stop (as if killed) once this many *new* evaluations finished in this session; with
    /// several jobs, the ones already running still finish. For testing resume.
    pub stop_after: Option<usize>,
    /// Where progress updates go (a terminal bar, or nothing).
    pub progress: Box<dyn Progress>,
    /// Evaluations fixed in advance (the defaults' validation) to run on the worker slots a
    /// batch leaves idle; their outcomes stay in the [`exec::Fill`] for its owner.
    pub fill: Option<std::sync::Arc<exec::Fill>>,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            jobs: 1,
            stop_after: None,
            progress: Box::new(Quiet),
            fill: None,
        }
    }
}

/// What a tuning session ended with.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// `None` when the session was stopped by [`Options::stop_after`].
    pub termination: Option<Termination>,
    /// Evaluations finished, replayed ones included.
    pub evaluations: usize,
    /// Sequential iterations (the initial design not counted).
    pub iterations: usize,
    /// Evaluations taken from the journal rather than run.
    pub replayed: usize,
    /// SPOT's best single evaluation: tuning-scale x and y (of this run's own evaluations,
    /// warm-start ones aside).
    pub best: Option<(Vec<f64>, f64)>,
    /// The best configuration by mean over its replicates (D7).
    pub best_mean: Option<BestMean>,
    /// Every evaluation of the run in order, warm-start ones first.
    pub archive: Archive,
    /// The basins `model.escape` set aside, in order.
    pub escapes: Vec<infill::Escaped>,
}

/// Why a tuning session could not go on; each message tells the user what to do.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// The run folder could not be read or written.
    #[error(transparent)]
    RunDir(#[from] RunDirError),
    /// The journal could not be read or appended to.
    #[error("{path}: {source}")]
    Journal {
        /// The journal file.
        path: std::path::PathBuf,
        /// What the file system said.
        source: std::io::Error,
    },
    #[error(
        "the journal does not match this plan at evaluation {eval}: {what}. The folder was \
         written by a different spotlang version or edited by hand; use a new --out folder"
    )]
    /// The journal's evaluation `eval` is not what this plan would run (`what` says how).
    Mismatch {
        /// Index of the first evaluation that differs.
        eval: usize,
        /// What differs, in words.
        what: String,
    },
    /// The first `control.stop_after_failures` evaluations of this session all failed.
    #[error(
        "stopped: the first {count} evaluations all failed (control.stop_after_failures), the \
         last one with: {reason}. Fix the objective, then start again in a new --out folder"
    )]
    /// The objective's last error message, `reason`, after `count` failures in a row.
    Failing {
        /// Failures in a row, `control.stop_after_failures`.
        count: usize,
        /// The last failure's message.
        reason: String,
    },
}

/// `control.stop_after_failures` when a spec does not set it.
pub const DEFAULT_STOP_AFTER_FAILURES: usize = 5;

/// The least wall time between two writes of `state.json` while tuning runs.
const STATE_INTERVAL: std::time::Duration = std::time::Duration::from_secs(1);

/// The rows of one batch, in evaluation order.
struct Row {
    x: Vec<f64>,
    seed: u64,
}

/// One session of the loop: the archive and everything needed to extend it.
struct Session<'a> {
    plan: &'a Plan,
    dir: &'a Path,
    objective: &'a dyn Objective,
    opts: Options,
    previous: HashMap<usize, Record>,
    writer: journal::Writer,
    archive: Archive,
    replayed: usize,
    fresh: usize,
    /// Evaluations of the running batch finished so far (replayed ones included).
    batch_done: usize,
    /// The best successful value seen, replayed or run (the archive lags a batch behind).
    best_seen: Option<f64>,
    /// Failed evaluations run in this session before its first success, and the last reason.
    streak: usize,
    last_reason: String,
    failing: bool,
    /// Whether an evaluation run in this session succeeded.
    worked: bool,
    /// Warm-start evaluations at the head of the archive (not journalled as tuning, not
    /// counted in the budget): archive index = offset + tuning eval.
    offset: usize,
}

impl Session<'_> {
    fn update(&self, iteration: usize) -> Update {
        Update {
            done: self.archive.len() - self.offset,
            budget: self.plan.control.fun_evals,
            iteration,
            best: self.best_seen,
            replayed: self.replayed,
        }
    }

    fn see(&mut self, y: Option<f64>) {
        if let Some(v) = y.filter(|v| v.is_finite()) {
            self.best_seen = Some(self.best_seen.map_or(v, |b| b.min(v)));
        }
    }

    /// Seeds for the batch `points` (D2): seed_fun plus the number of earlier evaluations of
    /// the same point, counted over the archive and the earlier rows of the batch.
    fn rows(&self, points: Vec<Vec<f64>>) -> Vec<Row> {
        let c = &self.plan.control;
        let mut out: Vec<Row> = Vec::with_capacity(points.len());
        for x in points {
            let seed = if c.noise {
                let earlier =
                    self.archive.count(&x) + out.iter().filter(|r| archive::same(&r.x, &x)).count();
                c.seed_fun + earlier as u64
            } else {
                c.seed_fun
            };
            out.push(Row { x, seed });
        }
        out
    }

    /// Evaluates (or replays) a batch and appends it to the archive. Returns false when the
    /// session was asked to stop before the batch completed (nothing of it is archived then;
    /// what finished is in the journal).
    fn run_batch(&mut self, points: Vec<Vec<f64>>, iteration: usize) -> Result<bool, EngineError> {
        let rows = self.rows(points);
        let base = self.archive.len() - self.offset;
        self.batch_done = 0;
        let mut results: Vec<Option<Option<f64>>> = vec![None; rows.len()];
        let mut tasks: Vec<(usize, Task)> = Vec::new();
        let mut broken: Vec<(usize, Params, String)> = Vec::new();
        for (i, row) in rows.iter().enumerate() {
            let eval = base + i;
            if let Some(rec) = self.previous.get(&eval) {
                let replay_x: Vec<f64> = row.x.iter().map(|v| roundtrip(*v)).collect();
                if !archive::same(&rec.x, &replay_x) {
                    return Err(EngineError::Mismatch {
                        eval,
                        what: format!("x is {:?} in the journal, {:?} in the replay", rec.x, row.x),
                    });
                }
                if rec.seed != row.seed {
                    return Err(EngineError::Mismatch {
                        eval,
                        what: format!(
                            "seed is {} in the journal, {} in the replay",
                            rec.seed, row.seed
                        ),
                    });
                }
                let y = match rec.status {
                    Status::Ok => rec.y,
                    Status::Failed => None,
                };
                results[i] = Some(y);
                self.replayed += 1;
                self.batch_done += 1;
                self.see(y);
                continue;
            }
            match self.plan.params(&row.x, None) {
                Ok(params) => tasks.push((
                    i,
                    Task {
                        params,
                        seed: row.seed,
                    },
                )),
                Err(e) => {
                    broken.push((i, Params::new(), format!("cannot compute parameters: {e}")));
                }
            }
        }
        let mut stop = self.stop_reached();
        // Parameters that cannot be computed are failed evaluations, journalled like any other.
        for (i, params, error) in broken {
            if stop {
                break;
            }
            let outcome = ExecOutcome {
                result: Err(EvalError::Invalid(error)),
                seconds: 0.0,
            };
            results[i] = Some(self.record(base + i, iteration, &rows[i], params, &outcome)?);
            stop = self.stop_reached();
        }
        if !stop && !tasks.is_empty() {
            let just_tasks: Vec<Task> = tasks.iter().map(|(_, t)| t.clone()).collect();
            let mut failure: Option<EngineError> = None;
            let mut finished: Vec<(usize, Option<f64>)> = Vec::new();
            let (objective, jobs) = (self.objective, self.opts.jobs);
            let fill = self.opts.fill.clone();
            exec::evaluate_all_filled(
                objective,
                &just_tasks,
                jobs,
                fill.as_deref(),
                |j, outcome| {
                    let (i, task) = &tasks[j];
                    match self.record(base + i, iteration, &rows[*i], task.params.clone(), outcome)
                    {
                        Ok(y) => finished.push((*i, y)),
                        Err(e) => {
                            failure.get_or_insert(e);
                            return false;
                        }
                    }
                    !self.stop_reached()
                },
            );
            if let Some(e) = failure {
                return Err(e);
            }
            // One fsync for the batch: each record was written when it finished.
            self.writer.sync().map_err(|source| EngineError::Journal {
                path: self.dir.join(run_dir::JOURNAL_FILE),
                source,
            })?;
            for (i, y) in finished {
                results[i] = Some(y);
            }
        }
        if results.iter().any(Option::is_none) {
            return Ok(false);
        }
        for (row, y) in rows.into_iter().zip(results) {
            self.archive
                .push(row.x, y.expect("checked above: every row has a result"));
        }
        Ok(true)
    }

    fn stop_reached(&self) -> bool {
        self.failing
            || progress::interrupted()
            || self.opts.stop_after.is_some_and(|n| self.fresh >= n)
    }

    /// Journals one finished evaluation (flushed before anything else happens) and returns
    /// its value for the archive.
    fn record(
        &mut self,
        eval: usize,
        iteration: usize,
        row: &Row,
        params: Params,
        outcome: &ExecOutcome,
    ) -> Result<Option<f64>, EngineError> {
        let (y, status, error, info) = match &outcome.result {
            Ok(ev) => (Some(ev.y), Status::Ok, None, ev.info.clone()),
            Err(e) => (None, Status::Failed, Some(e.to_string()), None),
        };
        let rec = Record {
            eval,
            phase: Phase::Tune,
            iteration,
            config: None,
            x: row.x.clone(),
            params,
            seed: row.seed,
            y,
            status,
            error,
            seconds: outcome.seconds,
            info,
        };
        self.writer
            .append(&rec)
            .map_err(|source| EngineError::Journal {
                path: self.dir.join(run_dir::JOURNAL_FILE),
                source,
            })?;
        self.fresh += 1;
        self.batch_done += 1;
        // The archive holds the value as it reads back from the journal, so a replay sees
        // bit for bit what this session saw.
        let y = y.map(roundtrip);
        self.see(y);
        let mut u = self.update(iteration);
        u.done += self.batch_done;
        if let Some(reason) = &rec.error {
            self.opts.progress.failure(&u, eval, reason);
            self.streak += 1;
            self.last_reason.clone_from(reason);
            let limit = self
                .plan
                .control
                .stop_after_failures
                .unwrap_or(DEFAULT_STOP_AFTER_FAILURES);
            // Once an evaluation of this session succeeded the objective works: later
            // failures are the search space's, not a broken setup.
            self.failing |= limit > 0 && self.streak >= limit && !self.worked;
        } else {
            self.worked = true;
        }
        self.opts.progress.evaluation(&u);
        Ok(y)
    }
}

/// A value as it reads back from its JSON text (identity with serde_json's exact float
/// parsing; kept so the guarantee does not depend on a crate feature).
fn roundtrip(y: f64) -> f64 {
    serde_json::to_string(&y)
        .ok()
        .and_then(|s| serde_json::from_str(&s).ok())
        .unwrap_or(y)
}

/// The initial design, repaired (D3), before replication: SPOT's `designLHD` (or uniform
/// random points) with the default configuration first when the plan asks for it.
pub fn initial_design(plan: &Plan, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    let d = &plan.control.design;
    let (lower, upper) = plan.bounds();
    let types = plan.types();
    let start: Vec<Vec<f64>> = if d.include_defaults {
        plan.default_x().into_iter().collect()
    } else {
        Vec::new()
    };
    let mut pts = match d.kind {
        DesignKind::Lhd => design::lhd(rng, &lower, &upper, &types, d.size, d.retries, &start),
        DesignKind::Uniform => {
            let mut v = start;
            v.extend(design::uniform(rng, &lower, &upper, &types, d.size));
            v
        }
    };
    for p in &mut pts {
        plan.repair(p);
    }
    pts
}

/// The rows of one iteration in SPOT's order: every proposal once, then the replicate copies
/// of the new ones (noise on: a proposal already evaluated, or repeated within the batch, is
/// evaluated once more and gets no copies).
fn expand(plan: &Plan, archive: &Archive, points: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let c = &plan.control;
    if !c.noise {
        return points;
    }
    let mut copies = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let repeated = archive.contains(p) || points[..i].iter().any(|q| archive::same(q, p));
        if !repeated {
            copies.extend(std::iter::repeat_n(
                p.clone(),
                c.evaluations_per_new_point() - 1,
            ));
        }
    }
    let mut rows = points;
    rows.extend(copies);
    rows
}

/// The warm-start evaluations of a journal, in order.
fn warm_records(path: &Path) -> std::io::Result<Vec<Record>> {
    Ok(journal::read(path)?
        .into_iter()
        .filter(|r| r.phase == Phase::Warm)
        .collect())
}

/// Runs (or resumes) the tuning phase of `plan` in the prepared run folder `dir`
/// ([`run_dir::prepare`]), appending every evaluation to its journal.
pub fn tune(
    plan: &Plan,
    dir: &Path,
    objective: &dyn Objective,
    opts: Options,
) -> Result<Outcome, EngineError> {
    let journal_path = dir.join(run_dir::JOURNAL_FILE);
    let jerr = |source| EngineError::Journal {
        path: journal_path.clone(),
        source,
    };
    let previous: HashMap<usize, Record> = journal::read(&journal_path)
        .map_err(jerr)?
        .into_iter()
        .filter(|r| r.phase == Phase::Tune)
        .map(|r| (r.eval, r))
        .collect();
    let state = State::read(dir)?;
    let fingerprint = run_dir::fingerprint(plan);
    let writer = journal::Writer::open(&journal_path).map_err(jerr)?;
    let mut s = Session {
        plan,
        dir,
        objective,
        opts,
        previous,
        writer,
        archive: Archive::default(),
        replayed: 0,
        fresh: 0,
        batch_done: 0,
        best_seen: None,
        streak: 0,
        last_reason: String::new(),
        failing: false,
        worked: false,
        offset: 0,
    };
    // Warm start: the evaluations copied into the journal come first, outside the budget.
    for r in warm_records(&journal_path).map_err(jerr)? {
        let y = match r.status {
            Status::Ok => r.y,
            Status::Failed => None,
        };
        s.see(y);
        s.archive.push(r.x, y);
        s.offset += 1;
    }
    let w = s.offset;
    // The plan in force at each archive size: earlier plans until a budget raise.
    let stages = continuation::Stages::new(plan, continuation::read(dir)?).shifted(w);
    let c = &stages.at(0).control;
    let mut rng = ChaCha8Rng::seed_from_u64(c.seed_spot);
    let mut sequential_seconds = 0.0;
    let mut iterations = 0;
    let mut escapes: Vec<infill::Escaped> = Vec::new();
    let mut warm: Option<crate::surrogate::WarmStart> = None;
    let save =
        |s: &Session, escapes: &[infill::Escaped], status, termination, iterations, seconds| {
            State {
                fingerprint: fingerprint.clone(),
                status,
                termination,
                evaluations: s.archive.len() - s.offset,
                iterations,
                sequential_seconds: seconds,
                escapes: escapes
                    .iter()
                    .map(|e| SetAside {
                        evaluations: e.evaluations,
                        best: e.best,
                        x: e.zone.center().to_vec(),
                    })
                    .collect(),
            }
            .write(dir)
        };

    // The warm-start evaluations take the place of as many design points.
    let design = if w == 0 {
        initial_design(stages.at(0), &mut rng)
    } else {
        let mut p = stages.at(0).clone();
        p.control.design.size = p.control.design.size.saturating_sub(w);
        if p.control.design.size == 0 {
            let mut start: Vec<Vec<f64>> = Vec::new();
            if p.control.design.include_defaults {
                start.extend(p.default_x());
            }
            start
        } else {
            initial_design(&p, &mut rng)
        }
    };
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(design.len() * c.design.replicates);
    for _ in 0..c.design.replicates.max(1) {
        rows.extend(design.iter().cloned());
    }
    rows.truncate(c.fun_evals - w);
    let design_rows = rows.len();
    let mut completed = s.run_batch(rows, 0)?;
    // state.json between iterations at most once a second (and at the end, below): a kill
    // then loses at most that second of the counted sequential time, and a run of cheap
    // evaluations does not pay a file creation and a rename per proposal (5-6 % of the
    // tuner's CPU on a 10-D run of the suite's worker objective).
    let mut saved: Option<Instant> = None;
    let termination = loop {
        if !completed {
            break None;
        }
        s.opts.progress.iteration(&s.update(iterations));
        if saved.is_none_or(|t| t.elapsed() >= STATE_INTERVAL) {
            save(
                &s,
                &escapes,
                RunStatus::Running,
                None,
                iterations,
                sequential_seconds,
            )?;
            saved = Some(Instant::now());
        }
        let plan = stages.at(s.archive.len());
        let c = &plan.control;
        if s.archive.len() >= c.fun_evals {
            break Some(Termination::Budget);
        }
        // A journalled continuation was run before, whatever the clock says now; otherwise
        // the time limit, counted over every session, decides.
        if !s.previous.contains_key(&(s.archive.len() - w)) {
            if let Some(st) = &state {
                if st.termination == Some(Termination::TimeLimit) {
                    sequential_seconds = sequential_seconds.max(st.sequential_seconds);
                    break Some(Termination::TimeLimit);
                }
                sequential_seconds = sequential_seconds.max(st.sequential_seconds);
            }
            if c.max_time.is_some_and(|m| sequential_seconds >= m * 60.0) {
                break Some(Termination::TimeLimit);
            }
        }
        iterations += 1;
        let live_before = s.fresh;
        let t0 = Instant::now();
        // Proposals beyond the budget would be computed only to be cut off: ask for no more
        // than the budget has room for. The kept ones are the same (each proposal of a batch
        // depends only on the earlier ones), so the result is too.
        let room = c.fun_evals - s.archive.len();
        let capped;
        let proposer = if c.batch > room {
            let mut p = plan.clone();
            p.control.batch = room;
            capped = p;
            &capped
        } else {
            plan
        };
        let points = infill::propose(proposer, &s.archive, &mut escapes, &mut warm, &mut rng);
        let points = if c.noise {
            points
        } else {
            infill::replace_duplicates(plan, &s.archive, points, &mut rng)
        };
        let mut batch = expand(plan, &s.archive, points);
        batch.truncate(c.fun_evals - s.archive.len());
        completed = s.run_batch(batch, iterations)?;
        if s.fresh > live_before {
            sequential_seconds += t0.elapsed().as_secs_f64();
        }
    };
    let status = if termination.is_some() {
        RunStatus::Finished
    } else {
        RunStatus::Interrupted
    };
    save(
        &s,
        &escapes,
        status,
        termination,
        iterations,
        sequential_seconds,
    )?;
    let mut last = s.update(iterations);
    if termination.is_none() {
        last.done += s.batch_done;
    }
    let reason = match termination {
        Some(t) => t.describe(),
        None if s.failing => "stopped after failures",
        None => "interrupted",
    };
    s.opts.progress.finish(&last, reason);
    if s.failing {
        return Err(EngineError::Failing {
            count: s.streak,
            reason: s.last_reason,
        });
    }
    // The run's result is its own evaluations, as the report's (warm-start ones aside).
    let own = if w == 0 {
        None
    } else {
        Some(Archive {
            x: s.archive.x[w..].to_vec(),
            y: s.archive.y[w..].to_vec(),
        })
    };
    let own = own.as_ref().unwrap_or(&s.archive);
    let best = own.best_single().map(|(i, y)| (own.x[i].clone(), y));
    let best_mean = own.best_complete_mean(design_rows, c);
    Ok(Outcome {
        termination,
        evaluations: s.archive.len() - w,
        iterations,
        replayed: s.replayed,
        best,
        best_mean,
        archive: s.archive,
        escapes,
    })
}
