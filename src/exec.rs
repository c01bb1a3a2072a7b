//! Runs batches of evaluations, sequentially or on `jobs` threads, with identical results.
//!
//! Determinism does not depend on scheduling: every [`Task`] carries its own seed from the plan,
//! and outcomes are returned in task order whatever order they finished in. Each finished
//! outcome is also handed to a callback on the calling thread as soon as it is ready (so the
//! journal can append and flush it before anything else happens). A panicking objective is
//! caught and becomes [`EvalError::Panicked`]; a non-finite value becomes a failure too.

use crate::objective::{EvalError, Evaluation, Objective};
use crate::value::Params;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Instant;

/// One evaluation to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    pub params: Params,
    pub seed: u64,
}

/// What came of one task.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub result: Result<Evaluation, EvalError>,
    /// Wall-clock seconds of this evaluation.
    pub seconds: f64,
}

/// Evaluates one task, turning panics and non-finite values into errors.
pub fn evaluate_one(objective: &dyn Objective, task: &Task) -> Outcome {
    let start = Instant::now();
    let result = match catch_unwind(AssertUnwindSafe(|| {
        objective.evaluate(&task.params, task.seed)
    })) {
        Ok(Ok(ev)) if !ev.y.is_finite() => Err(EvalError::Failed(format!(
            "objective returned a non-finite value ({})",
            ev.y
        ))),
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(std::string::ToString::to_string)
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(EvalError::Panicked(msg))
        }
    };
    Outcome {
        result,
        seconds: start.elapsed().as_secs_f64(),
    }
}

/// Evaluates `tasks` with up to `jobs` in parallel and returns the outcomes in task order.
///
/// `on_done(i, &outcome)` runs on the calling thread for every task as it finishes (in
/// completion order); returning `false` from it asks the executor to start no further tasks
/// (tasks already running still finish and are reported). Tasks never started are missing from
/// the result, which then holds `None` at their positions.
pub fn evaluate_all(
    objective: &dyn Objective,
    tasks: &[Task],
    jobs: usize,
    on_done: impl FnMut(usize, &Outcome) -> bool,
) -> Vec<Option<Outcome>> {
    evaluate_all_filled(objective, tasks, jobs, None, on_done)
}

/// Evaluations whose configuration and seed are fixed before anything needs them (such as the
/// default configuration's validation replicates), run on the worker slots a batch leaves
/// idle: a worker that finds no task of the batch left while others still run one takes the
/// next of these instead. Their outcomes are kept here, by key, until their owner collects
/// them ([`Fill::take_done`]); an evaluation's outcome depends only on its task, so running
/// it early changes nothing but when it runs.
#[derive(Debug, Default)]
pub struct Fill {
    queue: std::sync::Mutex<std::collections::VecDeque<(usize, Task)>>,
    done: std::sync::Mutex<Vec<(usize, Task, Outcome)>>,
}

impl Fill {
    /// A fill of `(key, task)` pairs, taken in this order.
    pub fn new(tasks: Vec<(usize, Task)>) -> Fill {
        Fill {
            queue: std::sync::Mutex::new(tasks.into()),
            done: std::sync::Mutex::new(Vec::new()),
        }
    }

    fn next(&self) -> Option<(usize, Task)> {
        self.queue.lock().ok()?.pop_front()
    }

    fn put(&self, key: usize, task: Task, outcome: Outcome) {
        if let Ok(mut d) = self.done.lock() {
            d.push((key, task, outcome));
        }
    }

    /// How many evaluations are still waiting for an idle slot.
    pub fn waiting(&self) -> usize {
        self.queue.lock().map_or(0, |q| q.len())
    }

    /// The finished evaluations, by key with their task, in the order they finished (and
    /// forgotten here).
    pub fn take_done(&self) -> Vec<(usize, Task, Outcome)> {
        self.done
            .lock()
            .map(|mut d| std::mem::take(&mut *d))
            .unwrap_or_default()
    }
}

/// [`evaluate_all`], with `fill`'s evaluations on the slots the batch leaves idle (with more
/// than one job: `jobs` workers start even for a smaller batch). The call returns when the
/// batch and the fill evaluations already started are done; the batch's outcomes, callbacks
/// and stop rule are those of [`evaluate_all`].
pub fn evaluate_all_filled(
    objective: &dyn Objective,
    tasks: &[Task],
    jobs: usize,
    fill: Option<&Fill>,
    mut on_done: impl FnMut(usize, &Outcome) -> bool,
) -> Vec<Option<Outcome>> {
    let mut out: Vec<Option<Outcome>> = vec![None; tasks.len()];
    let fill = fill.filter(|f| jobs > 1 && !tasks.is_empty() && f.waiting() > 0);
    let jobs = match fill {
        Some(_) => jobs,
        None => jobs.clamp(1, tasks.len().max(1)),
    };
    if jobs == 1 {
        for (i, t) in tasks.iter().enumerate() {
            let o = evaluate_one(objective, t);
            let go_on = on_done(i, &o);
            out[i] = Some(o);
            if !go_on {
                break;
            }
        }
        return out;
    }
    let next = AtomicUsize::new(0);
    // Batch tasks not yet finished: while some run, an idle worker may take a fill task.
    let unfinished = AtomicUsize::new(tasks.len());
    let stop = std::sync::atomic::AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<(usize, Outcome)>();
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            let tx = tx.clone();
            let (next, stop, unfinished) = (&next, &stop, &unfinished);
            scope.spawn(move || {
                loop {
                    if stop.load(Ordering::SeqCst) {
                        break;
                    }
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(t) = tasks.get(i) else {
                        // No batch task left: fill the slot while the batch still runs.
                        let Some(f) = fill else { break };
                        if unfinished.load(Ordering::SeqCst) == 0 || stop.load(Ordering::SeqCst) {
                            break;
                        }
                        let Some((key, t)) = f.next() else { break };
                        let o = evaluate_one(objective, &t);
                        f.put(key, t, o);
                        continue;
                    };
                    let o = evaluate_one(objective, t);
                    unfinished.fetch_sub(1, Ordering::SeqCst);
                    if tx.send((i, o)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        for (i, o) in rx {
            if !on_done(i, &o) {
                stop.store(true, Ordering::SeqCst);
            }
            out[i] = Some(o);
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::value::Value;

    struct Square;
    impl Objective for Square {
        fn evaluate(&self, p: &Params, seed: u64) -> Result<Evaluation, EvalError> {
            let x = p["x"].as_f64().unwrap_or(0.0);
            if seed == 13 {
                panic!("unlucky seed");
            }
            if seed == 7 {
                return Ok(Evaluation::value(f64::NAN));
            }
            Ok(Evaluation::value(x * x + seed as f64))
        }
    }

    fn tasks() -> Vec<Task> {
        (0..20u64)
            .map(|s| Task {
                params: [("x".to_string(), Value::Num(s as f64 / 4.0))]
                    .into_iter()
                    .collect(),
                seed: s,
            })
            .collect()
    }

    #[test]
    fn parallel_equals_sequential() {
        let t = tasks();
        let strip = |v: Vec<Option<Outcome>>| {
            v.into_iter()
                .map(|o| o.map(|o| o.result))
                .collect::<Vec<_>>()
        };
        let mut seen = Vec::new();
        let a = strip(evaluate_all(&Square, &t, 1, |_, _| true));
        let b = strip(evaluate_all(&Square, &t, 3, |i, _| {
            seen.push(i);
            true
        }));
        assert_eq!(a, b);
        seen.sort();
        assert_eq!(seen, (0..20).collect::<Vec<_>>());
        assert!(matches!(a[13], Some(Err(EvalError::Panicked(ref m))) if m.contains("unlucky")));
        assert!(matches!(a[7], Some(Err(EvalError::Failed(_)))));
        assert_eq!(a[2], Some(Ok(Evaluation::value(0.25 + 2.0))));
    }

    #[test]
    fn fill_tasks_run_only_on_idle_slots_and_change_no_batch_outcome() {
        let t = tasks();
        let strip = |v: Vec<Option<Outcome>>| {
            v.into_iter()
                .map(|o| o.map(|o| o.result))
                .collect::<Vec<_>>()
        };
        let extra: Vec<(usize, Task)> = (0..6)
            .map(|k| {
                let mut task = t[k].clone();
                task.seed += 100;
                (2 * k + 1, task)
            })
            .collect();
        // one job: no idle slot, nothing runs early
        let fill = Fill::new(extra.clone());
        let a = strip(evaluate_all_filled(
            &Square,
            &t[..3],
            1,
            Some(&fill),
            |_, _| true,
        ));
        assert_eq!(fill.waiting(), 6);
        assert!(fill.take_done().is_empty());
        // a batch of one on four jobs leaves three slots idle while it runs
        let b = strip(evaluate_all_filled(
            &Square,
            &t[..3],
            4,
            Some(&fill),
            |_, _| true,
        ));
        assert_eq!(a, b);
        let done = fill.take_done();
        assert_eq!(
            done.len() + fill.waiting(),
            6,
            "each fill task runs once at most"
        );
        for (key, task, outcome) in done {
            let (k, want) = extra.iter().find(|(k, _)| *k == key).expect("a fill key");
            assert_eq!((key, &task), (*k, want));
            assert_eq!(outcome.result, evaluate_one(&Square, want).result);
        }
    }

    /// Fill tasks (seed ≥ 100) count themselves; a batch task waits (up to 20 s) until all
    /// `want` of them ran, which they can only do on the slots the batch leaves idle.
    struct Waits {
        ran: AtomicUsize,
        want: usize,
    }
    impl Objective for Waits {
        fn evaluate(&self, _: &Params, seed: u64) -> Result<Evaluation, EvalError> {
            if seed >= 100 {
                self.ran.fetch_add(1, Ordering::SeqCst);
            } else {
                let t = Instant::now();
                while self.ran.load(Ordering::SeqCst) < self.want && t.elapsed().as_secs() < 20 {
                    std::thread::sleep(std::time::Duration::from_millis(1));
                }
            }
            Ok(Evaluation::value(seed as f64))
        }
    }

    #[test]
    fn idle_slots_run_the_fill_while_the_batch_waits() {
        let t = tasks();
        let extra: Vec<(usize, Task)> = (0..5)
            .map(|k| {
                (
                    k,
                    Task {
                        params: Params::new(),
                        seed: 100 + k as u64,
                    },
                )
            })
            .collect();
        let obj = Waits {
            ran: AtomicUsize::new(0),
            want: 5,
        };
        let fill = Fill::new(extra);
        let out = evaluate_all_filled(&obj, &t[..1], 2, Some(&fill), |_, _| true);
        assert_eq!(
            out[0].as_ref().map(|o| o.result.clone()),
            Some(Ok(Evaluation::value(0.0)))
        );
        let mut keys: Vec<usize> = fill.take_done().into_iter().map(|(k, _, _)| k).collect();
        keys.sort();
        assert_eq!(keys, vec![0, 1, 2, 3, 4]);
        assert_eq!(fill.waiting(), 0);
    }

    #[test]
    fn stop_request_is_honoured() {
        let t = tasks();
        let r = evaluate_all(&Square, &t, 1, |i, _| i < 4);
        assert_eq!(r.iter().filter(|o| o.is_some()).count(), 5);
    }
}
