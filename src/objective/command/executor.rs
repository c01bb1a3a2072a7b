//! The executor's side of the command objective: workers started through `srun`, built-in
//! objectives served by `spotlang worker`, and retries of evaluations whose worker was lost.

use super::process::Launch;
use super::{CommandObjective, resolve_program, unavailable};
use crate::executor::{Executor, ExecutorKind};
use crate::objective::{BuildError, Context, EvalError, Objective};
use crate::plan::{CommandMode, Plan};
use crate::value::Params;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::AtomicU64;

/// The attempts log in the run folder's `logs/`: one JSON line per lost attempt.
pub const ATTEMPTS_FILE: &str = "attempts.jsonl";

/// What error replies of `spotlang worker` are prefixed with by the protocol layer.
const ERROR_REPLY: &str = "program reported an error: ";

/// Sets the retry limit and attempts log of `obj`, and for the Slurm executor starts every
/// worker through `srun`.
pub fn apply(obj: &mut CommandObjective, exec: &Executor, ctx: &Context) -> Result<(), BuildError> {
    obj.retries = exec.retries;
    obj.attempts = ctx
        .log_dir
        .as_ref()
        .map(|d| Mutex::new(d.join(ATTEMPTS_FILE)));
    if exec.kind == ExecutorKind::Slurm {
        through_srun(&mut obj.launch, exec, ctx)?;
    }
    Ok(())
}

/// A built-in objective run by `spotlang worker` processes, for executors that run
/// evaluations outside the spotlang process; `None` when the plan's executor runs built-ins
/// in-process (local).
pub fn builtin_worker(
    plan: &Plan,
    ctx: &Context,
) -> Result<Option<Box<dyn Objective>>, BuildError> {
    let exec = &plan.control.executor;
    if exec.kind == ExecutorKind::Local {
        return Ok(None);
    }
    let name = plan.experiment.objective.clone();
    let exe = std::env::current_exe().map_err(|e| BuildError::Unavailable {
        name: name.clone(),
        reason: format!("cannot find the spotlang binary to start `spotlang worker`: {e}"),
    })?;
    if let Some(dir) = &ctx.log_dir {
        std::fs::create_dir_all(dir).map_err(|e| BuildError::Unavailable {
            name: name.clone(),
            reason: format!("cannot create log folder `{}`: {e}", dir.display()),
        })?;
    }
    let cwd = std::path::absolute(&ctx.spec_dir).unwrap_or_else(|_| ctx.spec_dir.clone());
    let mut obj = CommandObjective {
        launch: Launch {
            program: exe,
            args: vec!["worker".into(), name],
            cwd: if cwd.as_os_str().is_empty() {
                PathBuf::from(".")
            } else {
                cwd
            },
            env: Vec::new(),
            log_dir: ctx.log_dir.clone(),
            mode: CommandMode::Worker,
            term_first: false,
        },
        timeout: None,
        next_id: AtomicU64::new(0),
        started: AtomicU64::new(0),
        pool: super::Pool::new(ctx.jobs),
        retries: 0,
        attempts: None,
        builtin: true,
    };
    apply(&mut obj, exec, ctx)?;
    Ok(Some(Box::new(obj)))
}

/// Rewrites `launch` to `srun [settings] -- program args`. `srun` starts a job step when
/// the driver runs inside an allocation, and a job of its own otherwise.
fn through_srun(launch: &mut Launch, exec: &Executor, ctx: &Context) -> Result<(), BuildError> {
    let path_var = launch
        .env
        .iter()
        .find(|(k, _)| k == "PATH")
        .map(|(_, v)| v.into())
        .or_else(|| std::env::var_os("PATH"));
    let srun = resolve_program("srun", &ctx.spec_dir, path_var).map_err(|e| {
        unavailable(format!(
            "the slurm executor starts workers with `srun`, but {e}; run on a Slurm login node \
             or inside an allocation, or use `--executor local`"
        ))
    })?;
    let mut args = exec.srun_args();
    args.push("--".into());
    args.push(launch.program.display().to_string());
    args.append(&mut launch.args);
    launch.program = srun;
    launch.args = args;
    launch.term_first = true;
    // The driver's pid means nothing on another node: a worker that watches SPOTLANG_PID
    // (the Python helper) watches its parent, Slurm's step daemon, instead.
    if !launch.env.iter().any(|(k, _)| k == "SPOTLANG_PID") {
        launch.env.push(("SPOTLANG_PID".into(), String::new()));
    }
    Ok(())
}

/// The failure an evaluation is journalled with once its retries are spent. Without retries
/// the journal says how the worker was lost (`reason` alone may read as a crash of its own).
pub fn spent(reason: String, why: &str, attempts: usize, retries: usize) -> EvalError {
    if retries == 0 {
        EvalError::Failed(format!("{reason} (worker lost: {why})"))
    } else {
        EvalError::Failed(format!(
            "{reason} (worker lost {attempts} times; retries spent)"
        ))
    }
}

/// A `spotlang worker` error reply as the in-process built-in would have journalled it.
pub fn builtin_message(msg: String) -> String {
    match msg.strip_prefix(ERROR_REPLY) {
        Some(m) => m.to_string(),
        None => msg,
    }
}

/// Appends one lost attempt to the attempts log (best effort: the log is for people).
pub fn record_attempt(
    obj: &CommandObjective,
    params: &Params,
    seed: u64,
    attempt: usize,
    why: &str,
    reason: &str,
    retry: bool,
) {
    let Some(path) = &obj.attempts else { return };
    let path = path
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let at = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64());
    let line = serde_json::json!({
        "seed": seed,
        "params": params,
        "attempt": attempt,
        "lost": why,
        "reason": reason,
        "then": if retry { "retried" } else { "failed" },
        "at": at,
    });
    if let Ok(mut f) = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&*path)
    {
        let _ = writeln!(f, "{line}");
    }
}
