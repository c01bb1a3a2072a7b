//! Where evaluations run: in or beside the spotlang process (`local`, the default) or as
//! Slurm job steps (`slurm`), set by `control.executor` or `spotlang run --executor`.
//!
//! The executor never changes a result. The driver (the `spotlang run` process) makes every
//! proposal and hands out seeds from the plan; a worker only answers `(params, seed)` requests
//! over the JSON-lines protocol of `docs/protocol.md`. Like `control.jobs`, the executor is left
//! out of the plan's fingerprint, so a run started locally can be resumed on a cluster and
//! the other way round (docs/cluster.md).

pub mod sbatch;

use serde::{Deserialize, Serialize};

/// Lost-worker retries when the spec sets none.
pub const DEFAULT_RETRIES: usize = 2;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExecutorKind {
    /// Built-in objectives in the spotlang process, command objectives as child processes.
    #[default]
    Local,
    /// Every worker is a Slurm job step started with `srun` (inside an allocation) or a job of
    /// its own (outside one).
    Slurm,
}

impl ExecutorKind {
    pub const NAMES: &[&str] = &["local", "slurm"];

    pub fn parse(s: &str) -> Option<ExecutorKind> {
        match s {
            "local" => Some(ExecutorKind::Local),
            "slurm" => Some(ExecutorKind::Slurm),
            _ => None,
        }
    }
}

/// The executor settings of a plan (`control.executor`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Executor {
    #[serde(rename = "type")]
    pub kind: ExecutorKind,
    /// Parallel workers; `None` leaves it to `--jobs` / `control.jobs`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub workers: Option<usize>,
    /// How often an evaluation whose worker was lost is run again before it counts as failed.
    pub retries: usize,
    /// Slurm partition (`srun --partition`); `None` uses the cluster's default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub partition: Option<String>,
    /// CPUs of each worker (`srun --cpus-per-task`).
    pub cpus_per_task: usize,
    /// Memory of each worker, in Slurm's notation (`srun --mem`, e.g. `"4G"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mem: Option<String>,
    /// Time limit of each worker, in Slurm's notation (`srun --time`, e.g. `"2:00:00"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
    /// Further `srun` arguments, passed as written before the program.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub srun_args: Vec<String>,
}

impl Default for Executor {
    fn default() -> Executor {
        Executor {
            kind: ExecutorKind::Local,
            workers: None,
            retries: DEFAULT_RETRIES,
            partition: None,
            cpus_per_task: 1,
            mem: None,
            time: None,
            srun_args: Vec::new(),
        }
    }
}

impl Executor {
    /// Whether this is the default (local, nothing set): then the plan leaves it out.
    pub fn is_default(&self) -> bool {
        *self == Executor::default()
    }

    /// Whether `srun` would start job steps in an existing allocation (the driver runs inside
    /// `sbatch`/`salloc`), rather than a new job per worker.
    pub fn inside_allocation() -> bool {
        std::env::var_os("SLURM_JOB_ID").is_some_and(|v| !v.is_empty())
    }

    /// The `srun` arguments that start one worker, up to (not including) the program.
    pub fn srun_args(&self) -> Vec<String> {
        let mut a = vec![
            "--quiet".to_string(),
            "--ntasks=1".to_string(),
            "--nodes=1".to_string(),
            format!("--cpus-per-task={}", self.cpus_per_task.max(1)),
            "--job-name=spotlang-worker".to_string(),
        ];
        if let Some(p) = &self.partition {
            a.push(format!("--partition={p}"));
        }
        if let Some(m) = &self.mem {
            a.push(format!("--mem={m}"));
        }
        if let Some(t) = &self.time {
            a.push(format!("--time={t}"));
        }
        a.extend(self.srun_args.iter().cloned());
        a
    }
}

/// Whether `s` is a Slurm time limit: minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS
/// (or `UNLIMITED`/`INFINITE`).
pub fn valid_time(s: &str) -> bool {
    if matches!(s, "UNLIMITED" | "INFINITE" | "unlimited" | "infinite") {
        return true;
    }
    let digits = |p: &str| !p.is_empty() && p.len() <= 6 && p.bytes().all(|b| b.is_ascii_digit());
    let (days, rest) = match s.split_once('-') {
        Some((d, r)) => (Some(d), r),
        None => (None, s),
    };
    if days.is_some_and(|d| !digits(d)) {
        return false;
    }
    let parts: Vec<&str> = rest.split(':').collect();
    parts.iter().all(|p| digits(p)) && (1..=3).contains(&parts.len())
}

/// Whether `s` is a Slurm memory size: a whole number with an optional K, M, G or T.
pub fn valid_mem(s: &str) -> bool {
    let t = s
        .strip_suffix(['K', 'M', 'G', 'T', 'k', 'm', 'g', 't'])
        .unwrap_or(s);
    !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit())
}

/// What ended a worker that was lost rather than one whose evaluation failed, from the last
/// lines it (or `srun` on its behalf) wrote to stderr; `None` when nothing says so.
///
/// Slurm's step daemon writes `*** STEP 12.0 ON node CANCELLED AT … ***` (with `DUE TO TIME
/// LIMIT`, `DUE TO PREEMPTION` or `DUE TO NODE FAILURE` when that was the cause, `JOB` for a
/// whole job) into the task's stderr, and `srun` reports `task 0: Killed` / `Terminated` for a
/// task ended by a signal from outside, or a node failure.
pub fn lost_by_scheduler(stderr_tail: &[String]) -> Option<String> {
    // The step daemon's line says most, so it is looked for first, wherever it is.
    for line in stderr_tail.iter().rev() {
        let l = line.as_str();
        if l.contains("***") && l.contains("CANCELLED") {
            let why = if l.contains("DUE TO TIME LIMIT") {
                "past its Slurm time limit"
            } else if l.contains("DUE TO PREEMPTION") {
                "preempted by Slurm"
            } else if l.contains("DUE TO NODE FAIL") {
                "its node failed"
            } else {
                "cancelled by Slurm"
            };
            return Some(why.to_string());
        }
    }
    for line in stderr_tail.iter().rev() {
        let l = line.as_str();
        if !l.starts_with("srun: error:") {
            continue;
        }
        if l.contains("Node failure") || l.contains("NODE_FAIL") || l.contains("node failure") {
            return Some("its node failed".to_string());
        }
        if l.ends_with(": Killed") || l.ends_with(": Terminated") {
            return Some("its Slurm task was killed".to_string());
        }
    }
    None
}

/// Signals that end a process from outside (an operator, the OOM killer, a scheduler, a
/// shutdown) rather than from a fault of its own such as SIGSEGV or SIGABRT.
pub fn lost_by_signal(signal: i32) -> bool {
    matches!(signal, 1 | 2 | 3 | 9 | 15)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_left_out_and_srun_args_follow_the_settings() {
        assert!(Executor::default().is_default());
        let e = Executor {
            kind: ExecutorKind::Slurm,
            partition: Some("gpu".into()),
            cpus_per_task: 4,
            mem: Some("8G".into()),
            time: Some("1:00:00".into()),
            srun_args: vec!["--gres=gpu:1".into()],
            ..Executor::default()
        };
        assert!(!e.is_default());
        let a = e.srun_args();
        for want in [
            "--cpus-per-task=4",
            "--partition=gpu",
            "--mem=8G",
            "--time=1:00:00",
            "--gres=gpu:1",
        ] {
            assert!(a.iter().any(|x| x == want), "{want} missing from {a:?}");
        }
        assert_eq!(a.last().map(String::as_str), Some("--gres=gpu:1"));
    }

    #[test]
    fn scheduler_messages_name_the_loss() {
        let t = |s: &str| lost_by_scheduler(&[s.to_string()]);
        assert_eq!(
            t("slurmstepd-n1: error: *** STEP 2.0 ON n1 CANCELLED AT 2024-01-01T00:00:00 ***")
                .as_deref(),
            Some("cancelled by Slurm")
        );
        assert_eq!(
            t("slurmstepd: error: *** JOB 7 ON n1 CANCELLED AT 2024 DUE TO TIME LIMIT ***")
                .as_deref(),
            Some("past its Slurm time limit")
        );
        assert_eq!(
            t("*** STEP 3.1 ON n2 CANCELLED AT x DUE TO PREEMPTION ***").as_deref(),
            Some("preempted by Slurm")
        );
        assert_eq!(
            t("srun: error: n1: task 0: Terminated").as_deref(),
            Some("its Slurm task was killed")
        );
        let both = [
            "slurmstepd-vm: error: *** STEP 14.0 ON vm CANCELLED AT 2026-12-16T16:42:17 ***".into(),
            "srun: error: vm: task 0: Terminated".into(),
        ];
        assert_eq!(
            lost_by_scheduler(&both).as_deref(),
            Some("cancelled by Slurm")
        );
        assert_eq!(t("Traceback (most recent call last):"), None);
        assert_eq!(t("ValueError: CANCELLED is not a valid option"), None);
        assert!(valid_time("90") && valid_time("2:00:00") && valid_time("1-12"));
        assert!(!valid_time("2h") && !valid_time("") && !valid_time("1:2:3:4"));
        assert!(valid_mem("4G") && valid_mem("500") && !valid_mem("4 GB") && !valid_mem("G"));
        assert!(lost_by_signal(9) && lost_by_signal(15) && !lost_by_signal(11));
    }
}
