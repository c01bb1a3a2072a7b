//! More budget for a finished or stopped run: the record of budget raises (`budget.jsonl`)
//! and the plan in force at each point of the loop.
//!
//! A run folder belongs to one plan, except that its budget (`control.fun_evals`,
//! `control.max_time`) may be raised. Each raise appends one line to [`BUDGET_FILE`] with
//! when it happened, the limits before and after, how many tuning evaluations the journal
//! held at that moment, and the whole plan that was in force before it; `plan.json` then
//! holds the new plan. The loop replays the journal as on any resume, taking every decision
//! made while the archive held fewer evaluations than a raise's `at_evaluations` with the
//! plan in force then ([`Stages::at`]), so the replay meets the journal, and every later one
//! with the new plan. Where no decision depended on the budget the continued run equals a run
//! with the larger budget from the start (docs/engine.md lists where one does).

use super::run_dir::{self, RunDirError};
use crate::plan::Plan;
use serde::{Deserialize, Serialize};
use std::io;
use std::path::Path;

/// The record of budget raises in a run folder, one JSON line each, oldest first.
pub const BUDGET_FILE: &str = "budget.jsonl";

/// A budget: the two limits a continuation may raise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// Total evaluations (`control.fun_evals`).
    pub fun_evals: usize,
    /// Minutes of the sequential phase; `None`: no limit.
    pub max_time: Option<f64>,
}

impl Limits {
    /// The limits `plan` runs under.
    pub fn of(plan: &Plan) -> Limits {
        Limits {
            fun_evals: plan.control.fun_evals,
            max_time: plan.control.max_time,
        }
    }

    /// Whether `self` is at least `old` in both limits (no limit is the largest time).
    pub fn covers(&self, old: &Limits) -> bool {
        let time = match (old.max_time, self.max_time) {
            (_, None) => true,
            (None, Some(_)) => false,
            (Some(a), Some(b)) => b >= a,
        };
        self.fun_evals >= old.fun_evals && time
    }

    /// The limits in words, for messages (`fun_evals 60, max_time 5 min`).
    pub fn describe(&self) -> String {
        let time = self
            .max_time
            .map_or("no time limit".to_string(), |m| format!("max_time {m} min"));
        format!("fun_evals {}, {time}", self.fun_evals)
    }
}

/// One budget raise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Raise {
    /// When the raise was made, UTC (`YYYY-MM-DDTHH:MM:SSZ`).
    pub time: String,
    /// Tuning evaluations in the journal at the raise: decisions taken with fewer in the
    /// archive follow [`Raise::plan`].
    pub at_evaluations: usize,
    /// The limits before the raise.
    pub from: Limits,
    /// The limits after the raise.
    pub to: Limits,
    /// Fingerprint of the plan after the raise (what `plan.json` then holds).
    pub fingerprint: String,
    /// The plan in force before the raise.
    pub plan: Plan,
}

/// The raises recorded in `dir`, oldest first; none when the file does not exist.
pub fn read(dir: &Path) -> Result<Vec<Raise>, RunDirError> {
    let path = dir.join(BUDGET_FILE);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(source) => return Err(RunDirError::Io { path, source }),
    };
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|e| RunDirError::Corrupt {
                path: path.clone(),
                reason: format!("line {}: {e}", i + 1),
            })
        })
        .collect()
}

/// Appends `raise` to the folder's record (rewritten whole, through a rename).
pub fn append(dir: &Path, raise: &Raise) -> Result<(), RunDirError> {
    let path = dir.join(BUDGET_FILE);
    let mut text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == io::ErrorKind::NotFound => String::new(),
        Err(source) => return Err(RunDirError::Io { path, source }),
    };
    if !text.is_empty() && !text.ends_with('\n') {
        text.push('\n');
    }
    text.push_str(&serde_json::to_string(raise).expect("a Raise always serializes"));
    text.push('\n');
    run_dir::write_file(&path, text.as_bytes()).map_err(|source| RunDirError::Io { path, source })
}

/// The plans a run followed: the first from evaluation 0, each later one from the raise that
/// brought it in.
#[derive(Debug, Clone)]
pub struct Stages<'a> {
    /// (first archive size it governs, plan), in order; the last is the current plan.
    list: Vec<(usize, std::borrow::Cow<'a, Plan>)>,
}

impl<'a> Stages<'a> {
    /// The stages of a run folder whose current plan is `plan`.
    pub fn new(plan: &'a Plan, raises: Vec<Raise>) -> Stages<'a> {
        let mut list = Vec::with_capacity(raises.len() + 1);
        let mut from = 0;
        for r in raises {
            list.push((from, std::borrow::Cow::Owned(r.plan)));
            from = r.at_evaluations;
        }
        list.push((from, std::borrow::Cow::Borrowed(plan)));
        Stages { list }
    }

    /// The stages of a run whose archive starts with `warm` warm-start evaluations: every
    /// budget, and every raise point, counted over the archive.
    pub fn shifted(self, warm: usize) -> Stages<'a> {
        if warm == 0 {
            return self;
        }
        let list = self
            .list
            .into_iter()
            .map(|(from, p)| {
                let mut p = p.into_owned();
                p.control.fun_evals += warm;
                (from + warm, std::borrow::Cow::Owned(p))
            })
            .collect();
        Stages { list }
    }

    /// The plan in force when the archive holds `n` evaluations.
    pub fn at(&self, n: usize) -> &Plan {
        self.list
            .iter()
            .rev()
            .find(|(from, _)| *from <= n)
            .or(self.list.first())
            .map(|(_, p)| p.as_ref())
            .expect("there is always the current plan")
    }
}

/// The current time, UTC, as `YYYY-MM-DDTHH:MM:SSZ`.
pub fn now_utc() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    utc(secs)
}

/// Seconds since 1970 as a UTC date and time (the proleptic Gregorian calendar).
fn utc(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Days to civil date (Howard Hinnant's public-domain algorithm, restated).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_dates() {
        assert_eq!(utc(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(utc(1_798_761_599), "2026-12-31T23:59:59Z");
    }

    #[test]
    fn limits_cover() {
        let a = Limits {
            fun_evals: 50,
            max_time: Some(2.0),
        };
        let more = Limits {
            fun_evals: 60,
            max_time: None,
        };
        assert!(more.covers(&a));
        assert!(!a.covers(&more));
        let less_time = Limits {
            fun_evals: 60,
            max_time: Some(1.0),
        };
        assert!(!less_time.covers(&a));
    }

    #[test]
    fn stages_pick_the_plan_in_force() {
        let old = super::super::box_plan("sphere", &[0.0], &[1.0], 10);
        let mut new = old.clone();
        new.control.fun_evals = 20;
        let raise = Raise {
            time: now_utc(),
            at_evaluations: 10,
            from: Limits::of(&old),
            to: Limits::of(&new),
            fingerprint: run_dir::fingerprint(&new),
            plan: old,
        };
        let s = Stages::new(&new, vec![raise]);
        assert_eq!(s.at(0).control.fun_evals, 10);
        assert_eq!(s.at(9).control.fun_evals, 10);
        assert_eq!(s.at(10).control.fun_evals, 20);
        assert_eq!(s.at(15).control.fun_evals, 20);
    }
}
