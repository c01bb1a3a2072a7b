//! `command`: any external program, driven through a JSON-lines protocol (docs/protocol.md).
//!
//! The program reads one request per line on stdin (`{"id", "params", "seed"}`) and answers
//! each with one line on stdout (`{"id", "y"}` or `{"id", "error"}`). In worker mode one process
//! answers many requests, so a Python program imports its framework once; in per-eval mode each
//! evaluation starts a fresh process. Whatever the program does wrong (crash, early exit,
//! garbage, a reply to another request, NaN, overrunning its timeout) becomes an [`EvalError`]
//! naming the fault; the process is killed when it cannot be trusted and a new one starts for
//! the next evaluation. Results depend only on `(params, seed)`, never on which worker replied,
//! as long as the program itself keeps no state between requests.

mod executor;
mod pool;
mod process;
pub mod protocol;

pub use executor::{ATTEMPTS_FILE, builtin_worker};

use super::{BuildError, Context, EvalError, Evaluation, Objective};
use crate::plan::{CommandMode, CommandSpec, Plan};
use crate::value::Params;
use pool::{Lease, Pool};
use process::{Launch, Process};
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// The objective name a spec writes to run an external program.
pub const NAME: &str = "command";

/// How long a per-eval program may take to exit after it has replied before it is killed (its
/// reply is kept either way).
const PER_EVAL_EXIT_GRACE: Duration = Duration::from_secs(2);

/// Builds the objective for a plan with `objective = "command"`.
pub fn build(plan: &Plan, ctx: &Context) -> Result<Box<dyn Objective>, BuildError> {
    let spec =
        plan.experiment.command.as_ref().ok_or_else(|| {
            unavailable("the plan has no [objective] table with a `command`".into())
        })?;
    let mut obj = CommandObjective::new(spec, ctx)?;
    executor::apply(&mut obj, &plan.control.executor, ctx)?;
    Ok(Box::new(obj))
}

fn unavailable(reason: String) -> BuildError {
    BuildError::Unavailable {
        name: NAME.into(),
        reason,
    }
}

/// An external program as an objective.
pub struct CommandObjective {
    launch: Launch,
    timeout: Option<f64>,
    next_id: AtomicU64,
    started: AtomicU64,
    pool: Pool,
    /// Re-runs of an evaluation whose worker was lost ([`EvalError::Lost`]); 0 from `new`.
    retries: usize,
    /// Where each lost attempt is recorded (`logs/attempts.jsonl` of the run folder).
    attempts: Option<std::sync::Mutex<PathBuf>>,
    /// `spotlang worker` serving a built-in: its error replies are the built-in's own
    /// messages, journalled as the in-process objective would journal them.
    builtin: bool,
}

impl CommandObjective {
    /// Resolves the program and checks it can be started, without starting it.
    ///
    /// `argv[0]` containing a `/` is a path, relative ones against `ctx.spec_dir`; a bare name
    /// is looked up on `PATH` (the spec's `env.PATH` if it sets one). The working directory is
    /// `cwd` relative to the spec folder, or the spec folder itself, so relative arguments
    /// such as `train.py` name files beside the spec.
    pub fn new(spec: &CommandSpec, ctx: &Context) -> Result<CommandObjective, BuildError> {
        let (program, cwd) = preflight(spec, &ctx.spec_dir).map_err(|p| unavailable(p.reason))?;
        let args = spec.argv.get(1..).unwrap_or_default();
        if let Some(t) = spec.timeout
            && !(t.is_finite() && t > 0.0)
        {
            return Err(unavailable(format!(
                "`timeout` must be a positive number of seconds, got {t}"
            )));
        }
        if let Some(dir) = &ctx.log_dir {
            std::fs::create_dir_all(dir).map_err(|e| {
                unavailable(format!("cannot create log folder `{}`: {e}", dir.display()))
            })?;
        }
        Ok(CommandObjective {
            launch: Launch {
                program,
                args: args.to_vec(),
                cwd,
                env: spec
                    .env
                    .iter()
                    .map(|(k, v)| (k.clone(), v.clone()))
                    .collect(),
                log_dir: ctx.log_dir.clone(),
                mode: spec.mode,
                term_first: false,
            },
            timeout: spec.timeout,
            next_id: AtomicU64::new(0),
            started: AtomicU64::new(0),
            pool: Pool::new(ctx.jobs),
            retries: 0,
            attempts: None,
            builtin: false,
        })
    }

    /// The resolved program, always absolute (see [`resolve_program`]).
    pub fn program(&self) -> &Path {
        &self.launch.program
    }

    /// Processes started so far (restarts included): how tests and benchmarks see reuse.
    pub fn processes_started(&self) -> u64 {
        self.started.load(Ordering::SeqCst)
    }

    fn spawn(&self, slot: usize) -> Result<Process, EvalError> {
        self.started.fetch_add(1, Ordering::SeqCst);
        Process::spawn(&self.launch, slot).map_err(|e| {
            self.pool.free(slot);
            EvalError::Failed(format!("cannot start `{}`: {e}", self.launch.display()))
        })
    }

    /// When the running evaluation is due; none for a timeout too long for the clock (the
    /// checker refuses those, a hand-made plan may still hold one).
    fn deadline(&self) -> Option<(Instant, f64)> {
        let t = self.timeout?;
        let at = Instant::now().checked_add(Duration::try_from_secs_f64(t).ok()?)?;
        Some((at, t))
    }

    fn evaluate_worker(&self, id: u64, seed: u64, line: &str) -> Result<Evaluation, EvalError> {
        let mut p = loop {
            match self.pool.take(true) {
                Lease::Warm(mut p) => {
                    if !p.unfit_for_reuse() {
                        break p;
                    }
                    let slot = p.slot;
                    drop(p);
                    self.pool.free(slot);
                }
                Lease::Cold(slot) => break self.spawn(slot)?,
            }
        };
        match p.ask(id, seed, line, self.deadline(), false) {
            Ok(ev) => {
                self.pool.give_back(p);
                Ok(ev)
            }
            Err(f) if f.alive => {
                self.pool.give_back(p);
                Err(f.error)
            }
            Err(f) => {
                let slot = p.slot;
                drop(p);
                self.pool.free(slot);
                Err(f.error)
            }
        }
    }

    fn evaluate_once(&self, id: u64, seed: u64, line: &str) -> Result<Evaluation, EvalError> {
        let slot = match self.pool.take(false) {
            Lease::Cold(slot) => slot,
            Lease::Warm(p) => p.slot,
        };
        let deadline = self.deadline();
        let mut p = self.spawn(slot)?;
        let result = p.ask(id, seed, line, deadline, true);
        p.finish(PER_EVAL_EXIT_GRACE);
        drop(p);
        self.pool.free(slot);
        result.map_err(|f| f.error)
    }
}

impl Objective for CommandObjective {
    /// One evaluation; a lost worker's evaluation is run again, up to `retries` times, each
    /// lost attempt recorded in the attempts log (never in the journal).
    fn evaluate(&self, params: &Params, seed: u64) -> Result<Evaluation, EvalError> {
        let mut attempt = 0;
        loop {
            attempt += 1;
            let id = self.next_id.fetch_add(1, Ordering::SeqCst) + 1;
            let line = protocol::request_line(id, params, seed);
            let result = match self.launch.mode {
                CommandMode::Worker => self.evaluate_worker(id, seed, &line),
                CommandMode::PerEval => self.evaluate_once(id, seed, &line),
            };
            match result {
                Err(EvalError::Lost { reason, why }) => {
                    let retry = attempt <= self.retries;
                    executor::record_attempt(self, params, seed, attempt, &why, &reason, retry);
                    if !retry {
                        return Err(executor::spent(reason, &why, attempt, self.retries));
                    }
                }
                Err(EvalError::Failed(msg)) if self.builtin => {
                    return Err(EvalError::Failed(executor::builtin_message(msg)));
                }
                other => return other,
            }
        }
    }
}

/// Which key of the `[objective]` table a [`Preflight`] problem is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PreflightKey {
    /// `objective.command`: the program.
    Command,
    /// `objective.cwd`: the working folder.
    Cwd,
}

/// Why a command cannot start, found without starting it.
#[derive(Debug, Clone, PartialEq)]
pub struct Preflight {
    /// The key the diagnostic is labelled at.
    pub key: PreflightKey,
    /// What is wrong, in words.
    pub reason: String,
}

/// What can be known about a command before anything runs: the program (resolved as
/// [`resolve_program`] does) and the working directory (`cwd` relative to the spec's folder,
/// or that folder), both absolute. `spotlang check` and `spotlang run` call it before a run
/// folder is made. An empty `spec_dir` is the current folder (`spec.toml` has the parent "").
pub fn preflight(spec: &CommandSpec, spec_dir: &Path) -> Result<(PathBuf, PathBuf), Preflight> {
    let problem = |key, reason| Preflight { key, reason };
    let Some(argv0) = spec.argv.first() else {
        return Err(problem(PreflightKey::Command, "`command` is empty".into()));
    };
    let spec_dir = if spec_dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        spec_dir
    };
    let path_var = spec
        .env
        .get("PATH")
        .map(OsString::from)
        .or_else(|| std::env::var_os("PATH"));
    let program = resolve_program(argv0, spec_dir, path_var)
        .map_err(|r| problem(PreflightKey::Command, r))?;
    let cwd = absolute(&match &spec.cwd {
        Some(c) => spec_dir.join(c),
        None => spec_dir.to_path_buf(),
    });
    if !cwd.is_dir() {
        return Err(problem(
            PreflightKey::Cwd,
            format!(
                "working directory `{}` does not exist (`cwd` is relative to the spec file's \
                 folder)",
                cwd.display()
            ),
        ));
    }
    Ok((program, cwd))
}

/// Finds the program `argv0` names, as an absolute path, or says why it cannot be run.
///
/// Public so that a static check (`spotlang check`) can report a missing program without
/// building the objective.
pub fn resolve_program(
    argv0: &str,
    spec_dir: &Path,
    path_var: Option<OsString>,
) -> Result<PathBuf, String> {
    if argv0.is_empty() {
        return Err("the program name (`command[0]`) is empty".into());
    }
    if argv0.contains('/') || argv0.contains(std::path::MAIN_SEPARATOR) {
        let p = Path::new(argv0);
        let full = absolute(&spec_dir.join(p));
        return match check_executable(&full) {
            Ok(()) => Ok(full),
            Err(why) => Err(format!(
                "`{argv0}` {why} (looked for `{}`; relative paths are resolved against the \
                 spec file's folder)",
                full.display()
            )),
        };
    }
    let dirs: Vec<PathBuf> = path_var
        .map(|v| std::env::split_paths(&v).collect())
        .unwrap_or_default();
    let mut not_executable = None;
    for d in dirs {
        let candidate = absolute(&d.join(argv0));
        match check_executable(&candidate) {
            Ok(()) => return Ok(candidate),
            Err(Unrunnable::NotExecutable) if not_executable.is_none() => {
                not_executable = Some(candidate);
            }
            Err(_) => {}
        }
    }
    Err(match not_executable {
        Some(c) => format!(
            "`{argv0}` was found at `{}` but is not executable",
            c.display()
        ),
        None => format!("`{argv0}` was not found on PATH"),
    })
}

/// `p` made absolute against the current directory, `.` components dropped. The program path
/// must not stay relative: the child changes into its working directory before the program is
/// executed, and a relative path would then be looked up from there.
fn absolute(p: &Path) -> PathBuf {
    let p = if p.as_os_str().is_empty() {
        Path::new(".")
    } else {
        p
    };
    let p = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    p.components()
        .filter(|c| !matches!(c, std::path::Component::CurDir))
        .collect()
}

#[derive(Debug)]
enum Unrunnable {
    Missing,
    Directory,
    NotExecutable,
}

impl std::fmt::Display for Unrunnable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Unrunnable::Missing => "does not exist",
            Unrunnable::Directory => "is a directory, not a program",
            Unrunnable::NotExecutable => {
                "is not executable (`chmod +x` it, or name its interpreter first, e.g. \
                 [\"python3\", \"train.py\"])"
            }
        })
    }
}

fn check_executable(p: &Path) -> Result<(), Unrunnable> {
    let meta = std::fs::metadata(p).map_err(|_| Unrunnable::Missing)?;
    if meta.is_dir() {
        return Err(Unrunnable::Directory);
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        if meta.permissions().mode() & 0o111 == 0 {
            return Err(Unrunnable::NotExecutable);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bare_names_come_from_path() {
        let p = resolve_program("sh", Path::new("."), std::env::var_os("PATH")).unwrap();
        assert!(p.is_absolute() && p.ends_with("sh"), "{}", p.display());
        let e = resolve_program(
            "no-such-program-x7",
            Path::new("."),
            std::env::var_os("PATH"),
        )
        .unwrap_err();
        assert_eq!(e, "`no-such-program-x7` was not found on PATH");
        let e = resolve_program("sh", Path::new("."), None).unwrap_err();
        assert!(e.contains("not found on PATH"), "{e}");
    }

    #[test]
    fn paths_are_relative_to_the_spec_folder() {
        let dir = tempfile::tempdir().unwrap();
        let e = resolve_program("./train.sh", dir.path(), None).unwrap_err();
        assert!(e.starts_with("`./train.sh` does not exist"), "{e}");
        let script = dir.path().join("train.sh");
        std::fs::write(&script, "#!/bin/sh\n").unwrap();
        let e = resolve_program("./train.sh", dir.path(), None).unwrap_err();
        assert!(e.contains("is not executable"), "{e}");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
            let p = resolve_program("./train.sh", dir.path(), None).unwrap();
            assert_eq!(p, dir.path().join("train.sh"));
        }
        let e = resolve_program("sub/", dir.path(), None).unwrap_err();
        assert!(e.contains("does not exist"), "{e}");
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        let e = resolve_program("sub/", dir.path(), None).unwrap_err();
        assert!(e.contains("is a directory"), "{e}");
    }
}
