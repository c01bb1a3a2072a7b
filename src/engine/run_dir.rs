//! The run folder (D10): what the engine writes into it, how a rerun recognises its own
//! folder, and the small `state.json` that records how tuning ended.
//!
//! A folder belongs to one plan. Its fingerprint is the SHA-256 of the plan's JSON with
//! `control.jobs` left out (the number of parallel jobs never changes a result). Running a
//! spec into a folder whose `plan.json` differs is refused with the list of keys that differ,
//! since continuing would mix two experiments in one journal.
//!
//! **The folder is the user's, and spotlang writes only into its own.** A run goes into a
//! folder that does not exist yet (spotlang creates it), an empty one, or one that holds
//! spotlang's `plan.json`; any other existing folder is refused before anything is written
//! ([`claimable`]), so `--out .` in a project cannot overwrite its `results.csv`. Inside the
//! folder every file is written without following symbolic links ([`write_file`],
//! [`open_append`], [`ensure_dir`]): a link planted in a run folder is replaced or refused,
//! never written through. One process at a time writes a folder: [`lock`] holds an
//! exclusive advisory lock on `.lock` for the whole run, and the journal writer locks the
//! journal itself, so a second `spotlang run` into a busy folder is refused instead of
//! "resuming" what the first is still doing.

use crate::fsio::no_follow;
pub use crate::fsio::{ensure_dir, open_append, write_file};
use crate::plan::Plan;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// The compiled plan of the run; its fingerprint decides whether a rerun resumes.
pub const PLAN_FILE: &str = "plan.json";
/// One JSON line per evaluation, appended as each finishes: what a resume replays.
pub const JOURNAL_FILE: &str = "journal.jsonl";
/// Not one of D10's files: the engine's own record of how tuning ended (see [`State`]).
pub const STATE_FILE: &str = "state.json";
/// The folder of the command objective's per-worker stderr logs.
pub const LOGS_DIR: &str = "logs";
/// The lock file a run holds while it writes the folder ([`lock`]).
pub const LOCK_FILE: &str = ".lock";

/// Why a run folder could not be used; each message says what to do instead.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    /// A file of the folder could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the file system said.
        source: io::Error,
    },
    #[error(
        "{dir} holds a run of a different plan; refusing to mix them in one journal.\n\
         What changed (run folder → this spec):\n{}\n\
         Use another --out folder, or restore the spec (raising only control.fun_evals or \
         control.max_time continues a run).",
        .differences.iter().map(|d| format!("  - {d}")).collect::<Vec<_>>().join("\n")
    )]
    /// The folder holds a run of another plan (not only a raised budget).
    Changed {
        /// The run folder.
        dir: PathBuf,
        /// One line per differing leaf (see [`Difference`]).
        differences: Vec<String>,
    },
    /// A file of the folder does not parse.
    #[error("{path}: {reason}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// The folder exists and holds files that are not a run's; spotlang never writes there.
    #[error(
        "{dir} exists and is not a spotlang run folder (it holds {}); spotlang writes only \
         into a new folder, an empty one, or a run folder of its own. Use another --out folder.",
        .entries.join(", ")
    )]
    NotARunFolder {
        /// The folder.
        dir: PathBuf,
        /// The entries that are not spotlang's.
        entries: Vec<String>,
    },
    /// Another process holds the folder's lock.
    #[error(
        "{dir} is being written by another spotlang process{}; two runs must not share one \
         journal. Wait for it to finish, or use another --out folder.",
        .pid.as_ref().map(|p| format!(" (pid {p})")).unwrap_or_default()
    )]
    Busy {
        /// The run folder.
        dir: PathBuf,
        /// The process holding the lock, when the lock file names it.
        pid: Option<String>,
    },
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> RunDirError + '_ {
    move |source| RunDirError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The plan as JSON, without the keys that may differ between a run and its resumption.
fn comparable(plan: &Plan) -> serde_json::Value {
    let mut v = serde_json::to_value(plan).expect("a Plan always serializes (plain data)");
    if let Some(c) = v.get_mut("control").and_then(|c| c.as_object_mut()) {
        c.remove("jobs");
        c.remove("executor");
    }
    v
}

fn comparable_json(mut v: serde_json::Value) -> serde_json::Value {
    if let Some(c) = v.get_mut("control").and_then(|c| c.as_object_mut()) {
        c.remove("jobs");
        c.remove("executor");
    }
    v
}

/// Hex SHA-256 of the plan's JSON, `control.jobs` left out.
pub fn fingerprint(plan: &Plan) -> String {
    let json = serde_json::to_string(&comparable(plan)).expect("a Plan always serializes");
    Sha256::digest(json.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// One leaf where two plans differ: its key path, both values (`None`: absent) and whether
/// it follows from other differences rather than being set in the spec.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// The dotted key path of the leaf (`control.fun_evals`).
    pub key: String,
    /// The run folder's value.
    pub old: Option<serde_json::Value>,
    /// This spec's value.
    pub new: Option<serde_json::Value>,
    /// Whether the difference follows from others (e.g. the budget breakdown).
    pub derived: bool,
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let show = |v: &Option<serde_json::Value>| {
            v.as_ref()
                .map_or_else(|| "(absent)".to_string(), std::string::ToString::to_string)
        };
        write!(f, "{}: {} → {}", self.key, show(&self.old), show(&self.new))?;
        if self.derived {
            write!(f, " (follows from the above)")?;
        }
        Ok(())
    }
}

fn leaves(old: &serde_json::Value, new: &serde_json::Value) -> Vec<Difference> {
    use serde_json::Value as J;
    fn walk(path: &str, a: Option<&J>, b: Option<&J>, out: &mut Vec<Difference>) {
        match (a, b) {
            (Some(J::Object(x)), Some(J::Object(y))) => {
                let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                keys.sort();
                keys.dedup();
                for k in keys {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    walk(&p, x.get(k), y.get(k), out);
                }
            }
            (Some(J::Array(x)), Some(J::Array(y))) if x.len() == y.len() => {
                for (i, (p, q)) in x.iter().zip(y).enumerate() {
                    walk(&format!("{path}[{i}]"), Some(p), Some(q), out);
                }
            }
            (a, b) if a != b => out.push(Difference {
                key: path.to_string(),
                old: a.cloned(),
                new: b.cloned(),
                derived: false,
            }),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk("", Some(old), Some(new), &mut out);
    out
}

/// Every leaf where two JSON documents differ, as `path: old → new` lines, sorted by path.
pub fn differences(old: &serde_json::Value, new: &serde_json::Value) -> Vec<String> {
    leaves(old, new).iter().map(ToString::to_string).collect()
}

/// The differences between two plans (as JSON) that a run folder cares about (`control.jobs`
/// and the executor left out): those the user made in the spec first, then those derived
/// from them (the budget breakdown, the validation seeds, the deviation texts), marked as
/// such. What a rerun into a folder of another plan is refused with, and what
/// `spotlang plan --diff` prints.
pub fn plan_differences(old: serde_json::Value, new: serde_json::Value) -> Vec<Difference> {
    let derived = |d: &str| {
        ["budget.", "deviations", "validation.seed_start", "version"]
            .iter()
            .any(|p| d.starts_with(p))
    };
    let (user, mut rest): (Vec<Difference>, Vec<Difference>) =
        leaves(&comparable_json(old), &comparable_json(new))
            .into_iter()
            .partition(|d| !derived(&d.key));
    for d in &mut rest {
        d.derived = true;
    }
    user.into_iter().chain(rest).collect()
}

/// A plan as the JSON [`plan_differences`] compares.
pub fn plan_json(plan: &Plan) -> serde_json::Value {
    serde_json::to_value(plan).expect("a Plan always serializes (plain data)")
}

/// What [`prepare`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Prepared {
    /// A new folder: spec copy, plan.json and logs/ written.
    Fresh,
    /// The folder already held this plan: the run continues from its journal.
    Resumed,
}

/// Makes `dir` ready for `plan`: creates it with the spec copy (`spec.<ext>`, D10),
/// `plan.json` and `logs/`, or checks that an existing folder holds the same plan.
pub fn prepare(
    dir: &Path,
    plan: &Plan,
    source: Option<(&str, &str)>,
) -> Result<Prepared, RunDirError> {
    let plan_path = dir.join(PLAN_FILE);
    claimable(dir)?;
    match read_regular(&plan_path) {
        Ok(text) => {
            let old: serde_json::Value =
                serde_json::from_str(&text).map_err(|e| RunDirError::Corrupt {
                    path: plan_path.clone(),
                    reason: format!("not a plan: {e}"),
                })?;
            let diffs: Vec<String> = plan_differences(old, plan_json(plan))
                .iter()
                .map(ToString::to_string)
                .collect();
            if !diffs.is_empty() {
                return Err(RunDirError::Changed {
                    dir: dir.to_path_buf(),
                    differences: diffs,
                });
            }
            ensure_dir(&dir.join(LOGS_DIR)).map_err(io_err(dir))?;
            Ok(Prepared::Resumed)
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            let journal = dir.join(JOURNAL_FILE);
            if journal.exists() {
                return Err(RunDirError::Corrupt {
                    path: journal,
                    reason: format!("a journal without {PLAN_FILE}; not a spotlang run folder"),
                });
            }
            fs::create_dir_all(dir).map_err(io_err(dir))?;
            ensure_dir(&dir.join(LOGS_DIR)).map_err(io_err(dir))?;
            if let Some((text, ext)) = source {
                let p = dir.join(format!("spec.{ext}"));
                write_file(&p, text.as_bytes()).map_err(io_err(&p))?;
            }
            let json = serde_json::to_string_pretty(plan).expect("a Plan always serializes");
            write_atomic(&plan_path, &(json + "\n"))?;
            Ok(Prepared::Fresh)
        }
        Err(e) => Err(RunDirError::Io {
            path: plan_path,
            source: e,
        }),
    }
}

/// Writes through a temporary file and a rename, so a kill leaves the old or the new
/// content, never half of it.
fn write_atomic(path: &Path, text: &str) -> Result<(), RunDirError> {
    write_file(path, text.as_bytes()).map_err(io_err(path))
}

/// Reads a file that must be a regular file: a symbolic link in its place is an error, not
/// followed.
fn read_regular(path: &Path) -> io::Result<String> {
    match fs::symlink_metadata(path) {
        Ok(m) if !m.file_type().is_file() => Err(io::Error::new(
            io::ErrorKind::InvalidData,
            "not a regular file (spotlang does not follow links inside a run folder)",
        )),
        Ok(_) => fs::read_to_string(path),
        Err(e) => Err(e),
    }
}

/// Whether spotlang may write into `dir`: it does not exist, it is empty (a lock file
/// aside), or it holds a `plan.json` (a run folder; whether it is *this* plan's is
/// [`prepare`]'s question). Anything else is the user's folder and is refused.
pub fn claimable(dir: &Path) -> Result<(), RunDirError> {
    let entries = match fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io_err(dir)(e)),
    };
    let mut names: Vec<String> = Vec::new();
    for e in entries {
        let e = e.map_err(io_err(dir))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if name == PLAN_FILE {
            return Ok(());
        }
        if name != LOCK_FILE {
            names.push(name);
        }
    }
    if names.is_empty() {
        return Ok(());
    }
    names.sort();
    let shown = names.len().min(5);
    let mut entries: Vec<String> = names[..shown]
        .iter()
        .map(|n| format!("`{}`", crate::diagnostic::sanitize(n)))
        .collect();
    if names.len() > shown {
        entries.push(format!("{} more", names.len() - shown));
    }
    Err(RunDirError::NotARunFolder {
        dir: dir.to_path_buf(),
        entries,
    })
}

/// An exclusive hold on a run folder, released when dropped (or when the process dies, kill
/// -9 included: the operating system drops the lock with the last descriptor).
#[derive(Debug)]
pub struct Lock {
    _file: fs::File,
}

/// Claims `dir` for this process: refuses a folder spotlang may not write ([`claimable`]),
/// creates it if needed, and takes the exclusive lock on its `.lock` file (waiting for one
/// released within moments, `fsio::try_lock_patiently`), or says which process holds it.
pub fn lock(dir: &Path) -> Result<Lock, RunDirError> {
    use std::io::{Read, Seek, Write};
    claimable(dir)?;
    fs::create_dir_all(dir).map_err(io_err(dir))?;
    let path = dir.join(LOCK_FILE);
    let mut o = fs::OpenOptions::new();
    o.read(true).write(true).create(true).truncate(false);
    no_follow(&mut o);
    let mut file = o.open(&path).map_err(io_err(&path))?;
    if !crate::fsio::try_lock_patiently(&file).map_err(io_err(&path))? {
        let mut pid = String::new();
        let _ = file.read_to_string(&mut pid);
        let pid = pid.trim();
        return Err(RunDirError::Busy {
            dir: dir.to_path_buf(),
            pid: (!pid.is_empty() && pid.len() < 24).then(|| pid.to_string()),
        });
    }
    // The holder's pid, for the message a second process prints.
    let _ = file
        .set_len(0)
        .and_then(|()| file.rewind())
        .and_then(|()| writeln!(file, "{}", std::process::id()));
    // Checked again under the lock: another process may have filled the folder meanwhile.
    claimable(dir)?;
    Ok(Lock { _file: file })
}

/// How tuning stands, rewritten after the initial design and after every iteration.
///
/// The journal alone decides what a resumed run replays; this file adds what the journal
/// cannot say: why tuning stopped, and the sequential phase's elapsed time, so `max_time`
/// (D6) keeps counting across a resume and a run that ended on its time limit is not
/// extended by rerunning it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// The plan's fingerprint, checked against `plan.json` on resume.
    pub fingerprint: String,
    /// Whether tuning is running, was interrupted or finished.
    pub status: RunStatus,
    /// Why tuning ended; `None` while running or after an interruption.
    pub termination: Option<Termination>,
    /// Evaluations in the journal at the last write.
    pub evaluations: usize,
    /// Sequential iterations done at the last write.
    pub iterations: usize,
    /// Wall-clock seconds of the sequential phase, summed over sessions (approximate: the
    /// state is written at most once a second while tuning runs, so a kill loses up to that
    /// second and the iteration it cut short).
    pub sequential_seconds: f64,
    /// The basins `model.escape` has set aside so far, for the reader of the run (a resume
    /// rebuilds them by replaying the journal, not from here). Absent when there are none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub escapes: Vec<SetAside>,
}

/// One basin set aside (`model.escape`): its centre and best mean when it was set aside.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SetAside {
    /// Evaluations done at the time.
    pub evaluations: usize,
    /// The best mean of y in the basin then.
    pub best: f64,
    /// The basin's best point, tuning scale, in dimension order (as the journal's `x`).
    pub x: Vec<f64>,
}

/// Where a run's tuning phase stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// Tuning is under way (or was killed without a word).
    Running,
    /// Stopped before the end on request (the engine's `stop_after`).
    Interrupted,
    /// Tuning ended by its budget or time limit.
    Finished,
}

/// Why the tuning phase ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// `fun_evals` evaluations done.
    Budget,
    /// `max_time` reached (checked between iterations, D6).
    TimeLimit,
}

impl Termination {
    /// Why tuning ended, in words for the CLI and the report.
    pub fn describe(self) -> &'static str {
        match self {
            Termination::Budget => "budget exhausted",
            Termination::TimeLimit => "time limit reached",
        }
    }
}

impl State {
    /// The folder's state, `None` if it has none yet.
    pub fn read(dir: &Path) -> Result<Option<State>, RunDirError> {
        let path = dir.join(STATE_FILE);
        match read_regular(&path) {
            Ok(t) => serde_json::from_str(&t)
                .map(Some)
                .map_err(|e| RunDirError::Corrupt {
                    path,
                    reason: e.to_string(),
                }),
            Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(RunDirError::Io { path, source: e }),
        }
    }

    /// Writes `state.json` into `dir` atomically (a kill leaves the old or the new file).
    pub fn write(&self, dir: &Path) -> Result<(), RunDirError> {
        let json = serde_json::to_string_pretty(self).expect("a State always serializes");
        write_atomic(&dir.join(STATE_FILE), &(json + "\n"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn differences_name_the_changed_keys() {
        let a = json!({"control": {"fun_evals": 50, "design": {"size": 10}}, "name": "x"});
        let b =
            json!({"control": {"fun_evals": 60, "design": {"size": 10}, "batch": 2}, "name": "x"});
        assert_eq!(
            differences(&a, &b),
            vec![
                "control.batch: (absent) → 2".to_string(),
                "control.fun_evals: 50 → 60".to_string()
            ]
        );
        assert!(differences(&a, &a).is_empty());
        let c = json!({"dims": [1, 2]});
        let d = json!({"dims": [1, 3]});
        assert_eq!(differences(&c, &d), vec!["dims[1]: 2 → 3".to_string()]);
    }
}
