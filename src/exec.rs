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
                .map(|s| s.to_string())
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
    mut on_done: impl FnMut(usize, &Outcome) -> bool,
) -> Vec<Option<Outcome>> {
    let mut out: Vec<Option<Outcome>> = vec![None; tasks.len()];
    let jobs = jobs.clamp(1, tasks.len().max(1));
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
    let stop = std::sync::atomic::AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<(usize, Outcome)>();
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            let tx = tx.clone();
            let (next, stop) = (&next, &stop);
            scope.spawn(move || {
                loop {
                    if stop.load(Ordering::SeqCst) {
                        break;
                    }
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(t) = tasks.get(i) else { break };
                    let o = evaluate_one(objective, t);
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
    fn stop_request_is_honoured() {
        let t = tasks();
        let r = evaluate_all(&Square, &t, 1, |i, _| i < 4);
        assert_eq!(r.iter().filter(|o| o.is_some()).count(), 5);
    }
}
