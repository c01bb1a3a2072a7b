//! Warm start (`control.warm_start`): the evaluations of earlier runs, mapped into this
//! plan's search space, that a new run begins with.
//!
//! An old evaluation is carried over by variable **name** and **natural-scale value**: its
//! journalled parameters are read back through this plan's dimensions (factor level → code,
//! transform inverted), so a variable may change its bounds, its transform or its place in
//! the spec. An evaluation is left out when a value lies outside the new bounds, names a
//! factor level that no longer exists, or differs from what the new spec fixes; a tuned
//! variable the old run did not have takes its default, and without one no evaluation can
//! be used. [`map`] says all of that as [`Issue`]s, which `spotlang check` turns into
//! diagnostics. Only the old runs' tuning evaluations are read (not their validation, not
//! their own warm start).
//!
//! The evaluations used are copied into the new journal as phase `warm` before anything
//! else, with `warm.json` naming each source and the SHA-256 of the journal read: the run
//! folder alone then reproduces and resumes the run, whatever happens to the old folders.

use crate::journal::{self, Phase, Record, Status};
use crate::plan::{Plan, VarType};
use crate::value::Value;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::Path;

/// What a warm-started run folder records of its sources.
pub const WARM_FILE: &str = "warm.json";

/// An earlier run, read.
#[derive(Debug, Clone)]
pub struct Source {
    /// Its plan, when the folder (or the journal's folder) has a `plan.json`.
    pub plan: Option<Plan>,
    /// The journal's records, in order.
    pub records: Vec<Record>,
    /// Hex SHA-256 of the journal's bytes.
    pub fingerprint: String,
}

/// Reads a run folder (its `plan.json` and `journal.jsonl`) or a journal file (with the
/// `plan.json` beside it, if any). The error is a sentence for the user.
pub fn load(path: &Path) -> Result<Source, String> {
    let (journal_path, folder) = if path.is_dir() {
        (path.join(super::run_dir::JOURNAL_FILE), path.to_path_buf())
    } else {
        let folder = path
            .parent()
            .map_or_else(|| Path::new(".").to_path_buf(), Path::to_path_buf);
        (path.to_path_buf(), folder)
    };
    let bytes = std::fs::read(&journal_path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound if path.is_dir() => {
            "the folder has no journal.jsonl (not a spotlang run folder)".to_string()
        }
        _ => e.to_string(),
    })?;
    let records = journal::read(&journal_path).map_err(|e| e.to_string())?;
    let plan = match std::fs::read_to_string(folder.join(super::run_dir::PLAN_FILE)) {
        Ok(t) => Some(
            serde_json::from_str::<Plan>(&t)
                .map_err(|e| format!("its plan.json is not a spotlang plan: {e}"))?,
        ),
        Err(_) => None,
    };
    Ok(Source {
        plan,
        records,
        fingerprint: Sha256::digest(&bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect(),
    })
}

/// Something a user should know about mapping one source into the new space.
#[derive(Debug, Clone, PartialEq)]
pub enum Issue {
    /// The old run tuned or measured another objective: its values mean something else.
    ObjectiveDiffers {
        /// The old run's objective.
        old: String,
        /// The new spec's objective.
        new: String,
    },
    /// No `plan.json` beside the journal: objective and fixed variables cannot be compared.
    NoPlan,
    /// An old tuned variable is neither tuned nor fixed in the new spec (renamed or removed):
    /// its values are ignored.
    OldVariableGone {
        /// The old variable.
        name: String,
    },
    /// An old tuned variable is fixed now: only evaluations at the fixed value are used.
    OldVariableFixed {
        /// The variable.
        name: String,
        /// Its fixed value in the new spec.
        value: Value,
        /// Evaluations left out (at another value).
        dropped: usize,
    },
    /// A new tuned variable the old run did not have: taken at its default, or (no default)
    /// nothing can be used.
    NewVariableMissing {
        /// The new variable.
        name: String,
        /// Its default, the value the old evaluations are taken at.
        default: Option<Value>,
    },
    /// Evaluations with a value outside the new bounds (natural scale), left out.
    OutsideBounds {
        /// The variable.
        name: String,
        /// The new lower bound, natural scale.
        lower: Value,
        /// The new upper bound, natural scale.
        upper: Value,
        /// Evaluations left out.
        dropped: usize,
    },
    /// Evaluations at a factor level the new spec does not have, left out.
    LevelRemoved {
        /// The factor.
        name: String,
        /// The level the new spec lacks.
        level: String,
        /// Evaluations left out.
        dropped: usize,
    },
    /// A fixed variable with another value (or only on one side).
    FixedDiffers {
        /// The fixed variable.
        name: String,
        /// Its value in the old run (`None`: not fixed there).
        old: Option<Value>,
        /// Its value in the new spec (`None`: not fixed here).
        new: Option<Value>,
    },
}

impl Issue {
    /// Whether the issue makes the warm start unusable (the spec does not run).
    pub fn is_error(&self) -> bool {
        matches!(
            self,
            Issue::ObjectiveDiffers { .. } | Issue::NewVariableMissing { default: None, .. }
        )
    }
}

/// One old evaluation, in the new space.
#[derive(Debug, Clone, PartialEq)]
pub struct Mapped {
    /// Tuning-scale point of the new plan.
    pub x: Vec<f64>,
    /// The old journal record, as read.
    pub record: Record,
}

/// The evaluations of `source` that carry over into `plan`, and what the user should know.
pub fn map(source: &Source, plan: &Plan) -> (Vec<Mapped>, Vec<Issue>) {
    let mut issues = Vec::new();
    let old = source.plan.as_ref();
    match old {
        None => issues.push(Issue::NoPlan),
        Some(o) if o.experiment.objective != plan.experiment.objective => {
            issues.push(Issue::ObjectiveDiffers {
                old: o.experiment.objective.clone(),
                new: plan.experiment.objective.clone(),
            });
        }
        Some(_) => {}
    }
    if let Some(o) = old {
        let mut names: Vec<&String> = o.fixed.keys().chain(plan.fixed.keys()).collect();
        names.sort();
        names.dedup();
        for name in names {
            let (a, b) = (o.fixed.get(name), plan.fixed.get(name));
            let tuned_now = plan.dimensions.iter().any(|d| &d.name == name);
            let tuned_then = o.dimensions.iter().any(|d| &d.name == name);
            if a != b && !tuned_now && !tuned_then {
                issues.push(Issue::FixedDiffers {
                    name: name.clone(),
                    old: a.cloned(),
                    new: b.cloned(),
                });
            }
        }
    }
    let tune: Vec<&Record> = source
        .records
        .iter()
        .filter(|r| r.phase == Phase::Tune)
        .collect();
    // The old run's tuned variables: from its plan, else every parameter it passed.
    let old_tuned: Vec<String> = match old {
        Some(o) => o.dimensions.iter().map(|d| d.name.clone()).collect(),
        None => {
            let mut v: Vec<String> = tune.iter().flat_map(|r| r.params.keys().cloned()).collect();
            v.sort();
            v.dedup();
            v.retain(|n| !plan.fixed.contains_key(n));
            v
        }
    };
    let mut keep = vec![true; tune.len()];
    for name in &old_tuned {
        if plan.dimensions.iter().any(|d| &d.name == name) {
            continue;
        }
        if let Some(value) = plan.fixed.get(name) {
            let mut dropped = 0;
            for (k, r) in keep.iter_mut().zip(&tune) {
                if *k && !same_value(r.params.get(name), value) {
                    *k = false;
                    dropped += 1;
                }
            }
            issues.push(Issue::OldVariableFixed {
                name: name.clone(),
                value: value.clone(),
                dropped,
            });
        } else if !plan.relative.iter().any(|r| &r.name == name) {
            issues.push(Issue::OldVariableGone { name: name.clone() });
        }
    }
    let mut xs: Vec<Vec<f64>> = vec![Vec::with_capacity(plan.dim()); tune.len()];
    for d in &plan.dimensions {
        let had = tune.iter().any(|r| r.params.contains_key(&d.name));
        if !had {
            let default = d.default.as_ref().map(|v| v.natural.clone());
            issues.push(Issue::NewVariableMissing {
                name: d.name.clone(),
                default: default.clone(),
            });
            match &d.default {
                Some(v) => xs.iter_mut().for_each(|x| x.push(v.tuning)),
                None => keep.iter_mut().for_each(|k| *k = false),
            }
            continue;
        }
        let mut outside = 0;
        let mut removed: Vec<(String, usize)> = Vec::new();
        for (i, r) in tune.iter().enumerate() {
            let t = match r.params.get(&d.name) {
                None => d.default.as_ref().map(|v| v.tuning).ok_or(None),
                Some(v) => tuning_value(d, v),
            };
            match t {
                Ok(t) => xs[i].push(t),
                Err(e) => {
                    xs[i].push(f64::NAN);
                    if keep[i] {
                        keep[i] = false;
                        match e {
                            Some(level) => match removed.iter_mut().find(|(l, _)| *l == level) {
                                Some((_, n)) => *n += 1,
                                None => removed.push((level, 1)),
                            },
                            None => outside += 1,
                        }
                    }
                }
            }
        }
        if outside > 0 {
            let (lower, upper) = if d.var_type == VarType::Factor {
                (
                    d.levels.first().cloned().unwrap_or(Value::Int(1)),
                    d.levels.last().cloned().unwrap_or(Value::Int(1)),
                )
            } else {
                (Value::Num(d.natural_lower), Value::Num(d.natural_upper))
            };
            issues.push(Issue::OutsideBounds {
                name: d.name.clone(),
                lower,
                upper,
                dropped: outside,
            });
        }
        for (level, dropped) in removed {
            issues.push(Issue::LevelRemoved {
                name: d.name.clone(),
                level,
                dropped,
            });
        }
    }
    let mut used = Vec::new();
    for ((r, x), k) in tune.iter().zip(xs).zip(keep) {
        if !k {
            continue;
        }
        let mut x = x;
        plan.repair(&mut x);
        let Ok(params) = plan.params(&x, None) else {
            continue;
        };
        let mut rec = (*r).clone();
        rec.params = params;
        rec.x = x.clone();
        used.push(Mapped { x, record: rec });
    }
    (used, issues)
}

fn same_value(a: Option<&Value>, b: &Value) -> bool {
    match (a, b) {
        (Some(a), b) if a == b => true,
        (Some(a), b) => match (a.as_f64(), b.as_f64()) {
            (Some(x), Some(y)) => close(x, y),
            _ => false,
        },
        (None, _) => false,
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

/// A natural-scale value as a tuning-scale coordinate of `d`: `Err(Some(level))` for a
/// factor level `d` lacks, `Err(None)` for a value outside its bounds or off its grid.
fn tuning_value(d: &crate::plan::Dimension, v: &Value) -> Result<f64, Option<String>> {
    if d.var_type == VarType::Factor {
        return match d.levels.iter().position(|l| same_value(Some(v), l)) {
            Some(i) => Ok((i + 1) as f64),
            None => Err(Some(match v {
                Value::Str(s) => s.clone(),
                other => other.to_string(),
            })),
        };
    }
    let natural = v.as_f64().ok_or(None)?;
    let t = d.transform.invert(natural).ok_or(None)?;
    let t = if d.var_type == VarType::Integer {
        t.round_ties_even()
    } else {
        t
    };
    let slack = 1e-9 * (d.upper - d.lower).abs().max(1.0);
    if t < d.lower - slack || t > d.upper + slack {
        return Err(None);
    }
    let t = t.clamp(d.lower, d.upper);
    // The rounded transforms and integers: the point must decode to the old value.
    match d.decode(t).as_f64() {
        Some(back) if close(back, natural) => Ok(t),
        _ => Err(None),
    }
}

/// What `warm.json` holds: each source as the spec names it, the fingerprint of the journal
/// read, and how many of its tuning evaluations were used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Used {
    /// The source as the spec writes it.
    pub source: String,
    /// Hex SHA-256 of the journal read, so a changed source is noticed.
    pub sha256: String,
    /// Tuning evaluations in the source.
    pub evaluations: usize,
    /// Of those, the ones mapped into the new space.
    pub used: usize,
}

/// The warm-start records of `used` sources for a new journal: phase `warm`, numbered from 0
/// in source order, each with the source and its old index in `info`.
pub fn records(mapped: &[(String, Vec<Mapped>)]) -> Vec<Record> {
    let mut out = Vec::new();
    for (source, list) in mapped {
        for m in list {
            let mut r = m.record.clone();
            let old_eval = r.eval;
            r.eval = out.len();
            r.phase = Phase::Warm;
            r.x.clone_from(&m.x);
            let mut info = serde_json::json!({ "source": source, "source_eval": old_eval });
            if let Some(old) = r.info.take() {
                info["source_info"] = old;
            }
            r.info = Some(info);
            if r.status == Status::Failed {
                r.y = None;
            }
            out.push(r);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::value::Params;

    fn rec(eval: usize, params: &[(&str, Value)], y: f64) -> Record {
        let mut p = Params::new();
        for (k, v) in params {
            p.insert((*k).to_string(), v.clone());
        }
        Record {
            eval,
            phase: Phase::Tune,
            iteration: 0,
            config: None,
            x: vec![],
            params: p,
            seed: 1,
            y: Some(y),
            status: Status::Ok,
            error: None,
            seconds: 0.0,
            info: None,
        }
    }

    #[test]
    fn maps_by_name_and_drops_what_is_outside() {
        let old = super::super::box_plan("branin", &[-5.0, 0.0], &[10.0, 15.0], 10);
        let mut new = super::super::box_plan("branin", &[0.0, 0.0], &[10.0, 15.0], 10);
        // The same variables, listed the other way round: mapped by name.
        new.dimensions.swap(0, 1);
        for (i, d) in new.dimensions.iter_mut().enumerate() {
            d.index = i;
        }
        let names: Vec<String> = old.dimensions.iter().map(|d| d.name.clone()).collect();
        let source = Source {
            plan: Some(old),
            records: vec![
                rec(
                    0,
                    &[(&names[0], Value::Num(-2.0)), (&names[1], Value::Num(3.0))],
                    5.0,
                ),
                rec(
                    1,
                    &[(&names[0], Value::Num(4.0)), (&names[1], Value::Num(3.0))],
                    1.0,
                ),
            ],
            fingerprint: String::new(),
        };
        let (used, issues) = map(&source, &new);
        assert_eq!(used.len(), 1);
        assert_eq!(used[0].x, vec![3.0, 4.0]);
        assert_eq!(used[0].record.y, Some(1.0));
        assert!(
            matches!(&issues[..], [Issue::OutsideBounds { dropped: 1, .. }]),
            "{issues:?}"
        );
    }

    #[test]
    fn other_objective_is_an_error() {
        let old = super::super::box_plan("sphere", &[0.0], &[1.0], 10);
        let new = super::super::box_plan("branin", &[0.0], &[1.0], 10);
        let source = Source {
            plan: Some(old),
            records: vec![],
            fingerprint: String::new(),
        };
        let (_, issues) = map(&source, &new);
        assert!(issues.iter().any(Issue::is_error), "{issues:?}");
    }
}
