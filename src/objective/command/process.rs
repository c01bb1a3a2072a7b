//! One running program: its three pipes, the threads that drain them, and how it is stopped.
//!
//! Every pipe is served by its own thread so that nothing the program does can block the
//! caller: a program that never reads its stdin cannot stall a write, one that never writes
//! cannot stall a read (the caller waits on a channel with a deadline), and stderr is drained
//! continuously so a chatty program never fills its pipe. Each program runs in its own process
//! group, and stopping it kills the whole group, so a shell wrapper's children go with it.
//!
//! The code has three places an executor of another kind (a batch scheduler) would replace:
//!
//! - **spawning**: [`Process::spawn`] builds the command and hands it to [`spawner`], the one
//!   long-lived thread that starts every program. On Linux each program is told to die with
//!   that thread (`PR_SET_PDEATHSIG`), which lives as long as spotlang, so a program is never
//!   orphaned when spotlang is killed, by SIGTERM, SIGINT or SIGKILL alike, even one that
//!   never reads its stdin and so would not notice the pipe closing.
//! - **reading replies with a deadline**: [`Process::ask`] → `await_reply`, which looks at the
//!   deadline before every line, so a program that prints blank lines without end is still
//!   timed out. Lines travel through a bounded channel: a program that floods its stdout is
//!   slowed by its own full pipe instead of growing spotlang's memory, and a stderr line is
//!   read in bounded chunks, so a gigabyte without a newline costs no more than a short line.
//! - **killing**: [`Process::kill`] / [`Process::finish`] kill the program's process group.

use super::protocol::{self, BadReply, quote};
use crate::objective::{EvalError, Evaluation};
use crate::plan::CommandMode;
use std::collections::VecDeque;
use std::fs::File;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, TryRecvError};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

/// Longest stdout line accepted (a reply with a large `info`); longer is garbage.
const MAX_LINE: u64 = 16 << 20;
/// Stderr lines remembered for failure reasons, and how many of them a reason quotes.
const TAIL_KEPT: usize = 20;
const TAIL_QUOTED: usize = 4;
const TAIL_LINE_CHARS: usize = 200;
/// How long a program that closed its stdout may take to exit before it is killed.
const EXIT_GRACE: Duration = Duration::from_secs(2);
/// How long to wait for the last stderr bytes of a program that has exited.
const STDERR_GRACE: Duration = Duration::from_millis(500);
/// How long a launcher stopped with SIGTERM first ([`Launch::term_first`]) gets to pass it on.
const TERM_GRACE: Duration = Duration::from_secs(3);
/// Stdout lines read ahead of the caller; beyond that the reader waits (and so, once its
/// pipe is full, does the program).
const LINES_AHEAD: usize = 64;
/// Stderr is read in pieces of at most this size, newline or not.
const STDERR_CHUNK: u64 = 64 << 10;
/// Blank lines an idle worker may print before it counts as babbling and is replaced.
const IDLE_BLANK_LINES: usize = 1024;

/// Everything needed to start the program, resolved once when the objective is built.
#[derive(Debug, Clone)]
pub struct Launch {
    pub program: PathBuf,
    pub args: Vec<String>,
    pub cwd: PathBuf,
    pub env: Vec<(String, String)>,
    pub log_dir: Option<PathBuf>,
    pub mode: CommandMode,
    /// Stop the program with SIGTERM, and a moment's grace, before SIGKILL: `srun` cancels its
    /// job step on SIGTERM, but a SIGKILLed `srun` leaves the step running.
    pub term_first: bool,
}

impl Launch {
    /// The resolved program, for messages.
    pub fn display(&self) -> String {
        self.program.display().to_string()
    }
}

/// What the stdout thread hands over.
enum Line {
    Text(String),
    TooLong,
    Closed,
}

/// A failed request, and whether the program survived it in a usable state.
#[derive(Debug)]
pub struct Failure {
    pub error: EvalError,
    /// False when the program was killed or has exited: it must not be asked again.
    pub alive: bool,
    /// For the log only (request ids, which would make the journal depend on scheduling).
    pub detail: Option<String>,
}

type Log = Option<Arc<Mutex<File>>>;

/// A started program.
pub struct Process {
    /// Pool slot, 1-based: names the stderr log file and is exported as `SPOTLANG_WORKER`.
    pub slot: usize,
    child: Child,
    stdin: Option<Sender<String>>,
    stdout: Receiver<Line>,
    stderr_tail: Arc<Mutex<VecDeque<String>>>,
    stderr_done: Receiver<()>,
    log: Log,
    reaped: bool,
    term_first: bool,
}

impl Process {
    pub fn spawn(launch: &Launch, slot: usize) -> std::io::Result<Process> {
        let mut cmd = Command::new(&launch.program);
        cmd.args(&launch.args)
            .current_dir(&launch.cwd)
            .env("PYTHONUNBUFFERED", "1")
            .env("SPOTLANG_WORKER", slot.to_string())
            .env("SPOTLANG_PID", std::process::id().to_string())
            .env("SPOTLANG_MODE", launch.mode.name())
            .envs(launch.env.iter().map(|(k, v)| (k, v)))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        sys::own_group(&mut cmd);
        let mut child = spawner::spawn(cmd, launch.term_first)?;
        let log = launch.log_dir.as_ref().and_then(|dir| {
            crate::fsio::open_append(&dir.join(format!("worker-{slot}.stderr")))
                .ok()
                .map(|f| Arc::new(Mutex::new(f)))
        });
        note(&log, &format!("process {} started", child.id()));
        let stdin = child.stdin.take().map(writer);
        let stdout = match child.stdout.take() {
            Some(out) => reader(out),
            None => {
                let (tx, rx) = mpsc::sync_channel(1);
                let _ = tx.send(Line::Closed);
                rx
            }
        };
        let stderr_tail = Arc::new(Mutex::new(VecDeque::new()));
        let (done_tx, stderr_done) = mpsc::channel();
        if let Some(err) = child.stderr.take() {
            drain_stderr(err, log.clone(), stderr_tail.clone(), done_tx);
        }
        Ok(Process {
            slot,
            child,
            stdin,
            stdout,
            stderr_tail,
            stderr_done,
            log,
            reaped: false,
            term_first: launch.term_first,
        })
    }

    /// Sends request `id` and waits for its reply until `deadline`. `once` closes stdin right
    /// after the request (per-eval mode), so the program sees end of input after one line.
    pub fn ask(
        &mut self,
        id: u64,
        seed: u64,
        line: &str,
        deadline: Option<(Instant, f64)>,
        once: bool,
    ) -> Result<Evaluation, Failure> {
        note(&self.log, &format!("request {id} (seed {seed})"));
        if let Some(tx) = &self.stdin {
            // A send error means the writer thread met a closed pipe: the program has gone,
            // which the stdout side reports with its exit status.
            let _ = tx.send(line.to_string());
        }
        if once {
            self.stdin = None;
        }
        let result = self.await_reply(id, deadline);
        if let Err(f) = &result {
            let detail = f
                .detail
                .as_ref()
                .map(|d| format!(" ({d})"))
                .unwrap_or_default();
            note(
                &self.log,
                &format!("request {id} failed: {}{detail}", f.error),
            );
        }
        result
    }

    fn await_reply(
        &mut self,
        id: u64,
        deadline: Option<(Instant, f64)>,
    ) -> Result<Evaluation, Failure> {
        loop {
            let msg = match deadline {
                Some((at, secs)) => {
                    // Looked at before every line, not only when none is waiting: a program
                    // printing blank lines without end is timed out all the same.
                    let left = at.saturating_duration_since(Instant::now());
                    let got = if left.is_zero() {
                        Err(RecvTimeoutError::Timeout)
                    } else {
                        self.stdout.recv_timeout(left)
                    };
                    match got {
                        Ok(m) => m,
                        Err(RecvTimeoutError::Timeout) => {
                            self.kill();
                            return Err(Failure {
                                error: EvalError::Timeout(secs),
                                alive: false,
                                detail: None,
                            });
                        }
                        Err(RecvTimeoutError::Disconnected) => Line::Closed,
                    }
                }
                None => self.stdout.recv().unwrap_or(Line::Closed),
            };
            match msg {
                Line::Text(s) if s.trim().is_empty() => continue,
                Line::Text(s) => {
                    return protocol::parse_reply(&s, id).map_err(
                        |BadReply {
                             error,
                             desynced,
                             detail,
                         }| {
                            if desynced {
                                self.kill();
                            }
                            Failure {
                                error,
                                alive: !desynced,
                                detail,
                            }
                        },
                    );
                }
                Line::TooLong => {
                    self.kill();
                    return Err(Failure {
                        error: EvalError::Failed(format!(
                            "garbage on stdout: a line longer than {} MiB",
                            MAX_LINE >> 20
                        )),
                        alive: false,
                        detail: None,
                    });
                }
                Line::Closed => {
                    let (status, by_itself) = self.finish(EXIT_GRACE);
                    let what = match (by_itself, status) {
                        (false, _) => {
                            "program closed its stdout without replying (killed it)".to_string()
                        }
                        (true, Some(st)) => exit_reason(st),
                        (true, None) => "program vanished before replying".to_string(),
                    };
                    let reason = format!("{what}{}", self.stderr_excerpt());
                    let exit = if by_itself { status } else { None };
                    return Err(Failure {
                        error: self.lost_or_failed(exit, reason),
                        alive: false,
                        detail: None,
                    });
                }
            }
        }
    }

    /// Waits up to `grace` for the program to exit by itself, then kills what is left of its
    /// group and reaps it. Returns the exit status and whether the exit came unforced.
    pub fn finish(&mut self, grace: Duration) -> (Option<ExitStatus>, bool) {
        if self.reaped {
            return (None, false);
        }
        let by_itself = sys::exits_within(&mut self.child, grace);
        if !by_itself {
            self.stop_gently();
        }
        // Children the program left behind go too; the leader is not reaped yet, so its pid
        // (the group id) cannot have been reused.
        sys::kill_group(&self.child);
        let _ = self.child.kill();
        let status = self.child.wait().ok();
        self.reaped = true;
        let _ = self.stderr_done.recv_timeout(STDERR_GRACE);
        (status, by_itself)
    }

    /// Whether an idle worker must be replaced before it is sent a request: it is gone
    /// (crashed, killed, or a one-shot program in worker mode), or it printed something after
    /// its last reply, which would otherwise be read as the next reply and cost that
    /// evaluation. The reason goes to the log; the caller drops the process.
    pub fn unfit_for_reuse(&mut self) -> bool {
        if self.reaped {
            return true;
        }
        let mut blank = 0;
        let stray = loop {
            match self.stdout.try_recv() {
                Ok(Line::Text(s)) if s.trim().is_empty() => {
                    blank += 1;
                    if blank > IDLE_BLANK_LINES {
                        break Some("printed blank lines without end after its reply".into());
                    }
                }
                Ok(Line::Text(s)) => break Some(format!("printed {} after its reply", quote(&s))),
                Ok(Line::TooLong) => break Some("printed an overlong line after its reply".into()),
                Ok(Line::Closed) | Err(TryRecvError::Disconnected | TryRecvError::Empty) => {
                    break None;
                }
            }
        };
        if let Some(what) = stray {
            self.kill();
            note(&self.log, &format!("process {what}; a new one takes over"));
            return true;
        }
        if !sys::exits_within(&mut self.child, Duration::ZERO) {
            return false;
        }
        let (status, _) = self.finish(Duration::ZERO);
        let how = status.map_or("ended".to_string(), |s| format!("ended ({s})"));
        note(
            &self.log,
            &format!("process {how} while idle; a new one takes over"),
        );
        true
    }

    /// Closes stdin: a well-behaved worker exits at end of input.
    pub fn close_stdin(&mut self) {
        self.stdin = None;
    }

    /// Kills the program's group at once (after SIGTERM for a [`Launch::term_first`]
    /// launcher) and reaps it.
    pub fn kill(&mut self) {
        if !self.reaped {
            self.stop_gently();
            sys::kill_group(&self.child);
            let _ = self.child.kill();
            let _ = self.child.wait();
            self.reaped = true;
        }
    }

    /// SIGTERM to the program alone, and up to [`TERM_GRACE`] for it to exit, when its launch
    /// asks for that (a scheduler's launcher cleans up on SIGTERM, not on SIGKILL).
    fn stop_gently(&mut self) {
        if self.term_first && !self.reaped {
            sys::terminate(&self.child);
            sys::exits_within(&mut self.child, TERM_GRACE);
        }
    }

    /// A program that ended from outside (a signal it did not raise itself, or its scheduler)
    /// is lost rather than failed: its evaluation is run again (crate::executor).
    fn lost_or_failed(&self, exit: Option<ExitStatus>, reason: String) -> EvalError {
        let tail: Vec<String> = self
            .stderr_tail
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .iter()
            .cloned()
            .collect();
        let why = crate::executor::lost_by_scheduler(&tail).or_else(|| {
            exit.and_then(sys::signal)
                .filter(|s| crate::executor::lost_by_signal(*s))
                .map(|s| format!("killed by signal {s}"))
        });
        match why {
            Some(why) => EvalError::Lost { reason, why },
            None => EvalError::Failed(reason),
        }
    }

    /// The last stderr lines, as a suffix for a failure reason (empty if there were none).
    fn stderr_excerpt(&self) -> String {
        let tail = self
            .stderr_tail
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let lines: Vec<&str> = tail
            .iter()
            .rev()
            .filter(|l| !l.trim().is_empty())
            .take(TAIL_QUOTED)
            .map(String::as_str)
            .collect();
        if lines.is_empty() {
            return String::new();
        }
        let mut lines = lines;
        lines.reverse();
        format!("; last stderr lines: {}", lines.join(" | "))
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        self.kill();
    }
}

fn exit_reason(status: ExitStatus) -> String {
    match status.code() {
        Some(0) => "program exited early (exit status 0) without replying".to_string(),
        Some(c) => format!("program crashed (exit status {c}) before replying"),
        None => match sys::signal(status) {
            Some(s) => format!(
                "program crashed (killed by signal {s}{}) before replying",
                signal_name(s).map(|n| format!(", {n}")).unwrap_or_default()
            ),
            None => format!("program crashed ({status}) before replying"),
        },
    }
}

fn signal_name(s: i32) -> Option<&'static str> {
    Some(match s {
        1 => "SIGHUP",
        2 => "SIGINT",
        4 => "SIGILL",
        6 => "SIGABRT",
        7 => "SIGBUS",
        8 => "SIGFPE",
        9 => "SIGKILL",
        11 => "SIGSEGV",
        13 => "SIGPIPE",
        15 => "SIGTERM",
        _ => return None,
    })
}

/// Appends a spotlang marker line to the program's stderr log, so log lines can be matched to
/// requests.
fn note(log: &Log, what: &str) {
    if let Some(f) = log {
        let mut f = f.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let _ = writeln!(f, "== spotlang: {what} ==");
    }
}

fn writer(mut stdin: ChildStdin) -> Sender<String> {
    let (tx, rx) = mpsc::channel::<String>();
    thread::spawn(move || {
        for line in rx {
            if stdin
                .write_all(line.as_bytes())
                .and_then(|_| stdin.flush())
                .is_err()
            {
                break;
            }
        }
    });
    tx
}

fn reader(out: impl Read + Send + 'static) -> Receiver<Line> {
    let (tx, rx) = mpsc::sync_channel(LINES_AHEAD);
    thread::spawn(move || {
        let mut r = BufReader::new(out);
        loop {
            let mut buf = Vec::new();
            let msg = match (&mut r).take(MAX_LINE + 1).read_until(b'\n', &mut buf) {
                Ok(0) | Err(_) => Line::Closed,
                Ok(n) if n as u64 > MAX_LINE && !buf.ends_with(b"\n") => Line::TooLong,
                Ok(_) => Line::Text(String::from_utf8_lossy(&buf).into_owned()),
            };
            let last = !matches!(msg, Line::Text(_));
            if tx.send(msg).is_err() || last {
                break;
            }
        }
    });
    rx
}

fn drain_stderr(
    err: impl Read + Send + 'static,
    log: Log,
    tail: Arc<Mutex<VecDeque<String>>>,
    done: Sender<()>,
) {
    thread::spawn(move || {
        let mut r = BufReader::new(err);
        let mut buf = Vec::new();
        // Whether `buf` continues a line whose start was an earlier piece.
        let mut continued = false;
        loop {
            buf.clear();
            let n = match (&mut r).take(STDERR_CHUNK).read_until(b'\n', &mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => n,
            };
            // A piece that filled the chunk without a newline is part of a longer line.
            let partial = !buf.ends_with(b"\n") && n as u64 == STDERR_CHUNK;
            if let Some(f) = &log {
                let mut f = f.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                let _ = f.write_all(&buf);
                if !partial && !buf.ends_with(b"\n") {
                    let _ = f.write_all(b"\n");
                }
            }
            let was_continued = std::mem::replace(&mut continued, partial);
            if was_continued {
                // The line's start is in the tail already (and cut short there).
                continue;
            }
            let text = String::from_utf8_lossy(&buf);
            let mut line: String = text
                .trim_end_matches(['\n', '\r'])
                .chars()
                .take(TAIL_LINE_CHARS)
                .collect();
            if partial || line.len() < text.trim_end_matches(['\n', '\r']).len() {
                line.push('…');
            }
            // Quoted in failure reasons, which reach the journal, reports and terminals.
            let line = crate::diagnostic::sanitize(&line).into_owned();
            let mut t = tail
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            if t.len() == TAIL_KEPT {
                t.pop_front();
            }
            t.push_back(line);
        }
        drop(done);
    });
}

/// The one place programs are started: a thread that lives as long as spotlang.
///
/// On Linux a program is asked to be killed when the thread that started it ends
/// (`PR_SET_PDEATHSIG` names the starting *thread*, not the process). Evaluations run on
/// short-lived threads, so they hand their command to this thread, which never ends before
/// the process does; when spotlang dies, however it dies, the kernel kills every program it
/// started. The program's own children are in its process group, which [`Process::kill`]
/// ends; a grandchild that escapes the group (a daemon) is beyond spotlang's reach.
mod spawner {
    use std::io;
    use std::process::{Child, Command};
    use std::sync::mpsc::{self, Sender};
    use std::sync::{Mutex, OnceLock};

    /// The command, whether it dies by SIGTERM instead of SIGKILL, and where the child goes.
    type Request = (Command, bool, Sender<io::Result<Child>>);

    fn queue() -> &'static Mutex<Sender<Request>> {
        static QUEUE: OnceLock<Mutex<Sender<Request>>> = OnceLock::new();
        QUEUE.get_or_init(|| {
            let (tx, rx) = mpsc::channel::<Request>();
            std::thread::Builder::new()
                .name("spotlang-spawner".into())
                .spawn(move || {
                    for (mut cmd, term, reply) in rx {
                        super::sys::die_with_parent(&mut cmd, term);
                        let _ = reply.send(cmd.spawn());
                    }
                })
                .map_or_else(
                    |e| eprintln!("spotlang: cannot start the spawner thread: {e}"),
                    |_| (),
                );
            Mutex::new(tx)
        })
    }

    /// Starts `cmd` on the spawner thread and returns the child; `term`: it is sent SIGTERM,
    /// not SIGKILL, when spotlang dies (`srun` cancels its job step on SIGTERM only).
    pub fn spawn(cmd: Command, term: bool) -> io::Result<Child> {
        let (tx, rx) = mpsc::channel();
        let sent = queue()
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .send((cmd, term, tx));
        if sent.is_err() {
            return Err(io::Error::other("the spawner thread has stopped"));
        }
        rx.recv()
            .unwrap_or_else(|_| Err(io::Error::other("the spawner thread has stopped")))
    }
}

#[cfg(unix)]
mod sys {
    use std::os::unix::process::{CommandExt, ExitStatusExt};
    use std::process::{Child, Command, ExitStatus};
    use std::time::{Duration, Instant};

    pub fn own_group(cmd: &mut Command) {
        cmd.process_group(0);
    }

    /// Linux: the child gets SIGKILL (SIGTERM with `term`) when the thread that starts it
    /// ends; if spotlang is already gone by the time the child runs, it ends itself at once.
    #[cfg(target_os = "linux")]
    pub fn die_with_parent(cmd: &mut Command, term: bool) {
        let signal = if term { libc::SIGTERM } else { libc::SIGKILL };
        // SAFETY: getpid(2) has no preconditions and touches no memory of ours.
        let parent = unsafe { libc::getpid() };
        // SAFETY: the closure runs in the forked child before exec; getppid(2), prctl(2) and
        // _exit(2) are async-signal-safe, touch no memory of ours, and the closure allocates
        // nothing, so no lock held by another thread at fork time is taken.
        unsafe {
            cmd.pre_exec(move || {
                if libc::prctl(libc::PR_SET_PDEATHSIG, signal) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                if libc::getppid() != parent {
                    libc::_exit(137);
                }
                Ok(())
            });
        }
    }

    /// Elsewhere there is no such request: a program that ignores the end of its stdin can
    /// outlive a killed spotlang.
    #[cfg(not(target_os = "linux"))]
    pub fn die_with_parent(_cmd: &mut Command, _term: bool) {}

    pub fn kill_group(child: &Child) {
        if let Ok(pid) = libc::pid_t::try_from(child.id()) {
            // SAFETY: kill(2) takes plain integers and touches no memory of ours. The group id
            // is the pid of a child we have not reaped, so it names our child's group.
            unsafe {
                libc::kill(-pid, libc::SIGKILL);
            }
        }
    }

    pub fn signal(status: ExitStatus) -> Option<i32> {
        status.signal()
    }

    pub fn terminate(child: &Child) {
        if let Ok(pid) = libc::pid_t::try_from(child.id()) {
            // SAFETY: as in `kill_group`; the pid is our unreaped child's.
            unsafe {
                libc::kill(pid, libc::SIGTERM);
            }
        }
    }

    /// Polls until the child has exited, without reaping it (so its pid stays ours).
    pub fn exits_within(child: &mut Child, grace: Duration) -> bool {
        let start = Instant::now();
        let mut pause = Duration::from_micros(200);
        loop {
            if exited(child) {
                return true;
            }
            if start.elapsed() >= grace {
                return false;
            }
            std::thread::sleep(pause);
            pause = (pause * 2).min(Duration::from_millis(10));
        }
    }

    #[cfg(target_os = "linux")]
    fn exited(child: &mut Child) -> bool {
        let pid: libc::id_t = child.id();
        // SAFETY: `info` is a zeroed, properly sized siginfo_t that waitid(2) fills in; WNOWAIT
        // leaves the child waitable, so std's later `wait` still reaps it.
        unsafe {
            let mut info: libc::siginfo_t = std::mem::zeroed();
            let r = libc::waitid(
                libc::P_PID,
                pid,
                &mut info,
                libc::WEXITED | libc::WNOHANG | libc::WNOWAIT,
            );
            r == 0 && info.si_pid() != 0
        }
    }

    /// Elsewhere there is no portable non-reaping poll: reap, and give up killing leftovers.
    #[cfg(not(target_os = "linux"))]
    fn exited(child: &mut Child) -> bool {
        matches!(child.try_wait(), Ok(Some(_)))
    }
}

#[cfg(not(unix))]
mod sys {
    use std::process::{Child, Command, ExitStatus};
    use std::time::{Duration, Instant};

    pub fn own_group(_cmd: &mut Command) {}

    pub fn die_with_parent(_cmd: &mut Command, _term: bool) {}

    pub fn kill_group(_child: &Child) {}

    pub fn terminate(_child: &Child) {}

    pub fn signal(_status: ExitStatus) -> Option<i32> {
        None
    }

    pub fn exits_within(child: &mut Child, grace: Duration) -> bool {
        let start = Instant::now();
        loop {
            if matches!(child.try_wait(), Ok(Some(_))) {
                return true;
            }
            if start.elapsed() >= grace {
                return false;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}
