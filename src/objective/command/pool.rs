//! Worker processes kept between evaluations, one per parallel job.
//!
//! An evaluation checks a process out, uses it alone, and hands it back; so a worker never
//! sees two requests at once and the protocol needs no multiplexing. Slots (1, 2, …) give each
//! live process a stable small number for its log file: a restarted worker reuses the slot
//! of the one it replaces, so `logs/` holds one file per parallel job, not one per restart.

use super::process::Process;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How long idle workers get to exit after their stdin is closed, all together, before the
/// rest are killed.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(2);

pub struct Pool {
    state: Mutex<State>,
    /// Idle processes kept at most (the number of parallel jobs).
    capacity: usize,
}

#[derive(Default)]
struct State {
    idle: Vec<Process>,
    /// `in_use[k - 1]`: slot k holds a process (idle or checked out) or is being started.
    in_use: Vec<bool>,
}

/// What `take` hands out.
pub enum Lease {
    /// A running worker, ready for a request.
    Warm(Process),
    /// A free slot to start a new process in.
    Cold(usize),
}

impl Pool {
    pub fn new(capacity: usize) -> Pool {
        Pool {
            state: Mutex::new(State::default()),
            capacity: capacity.max(1),
        }
    }

    fn state(&self) -> std::sync::MutexGuard<'_, State> {
        self.state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// An idle worker if there is one (`warm` true), else a free slot.
    pub fn take(&self, warm: bool) -> Lease {
        let mut st = self.state();
        if warm && let Some(p) = st.idle.pop() {
            return Lease::Warm(p);
        }
        let k = match st.in_use.iter().position(|u| !u) {
            Some(i) => i,
            None => {
                st.in_use.push(false);
                st.in_use.len() - 1
            }
        };
        st.in_use[k] = true;
        Lease::Cold(k + 1)
    }

    /// Returns a healthy worker for the next evaluation; beyond `capacity` idle ones (more
    /// evaluations ran at once than the pool was sized for) it is shut down instead.
    pub fn give_back(&self, p: Process) {
        let mut st = self.state();
        if st.idle.len() < self.capacity {
            st.idle.push(p);
        } else {
            let slot = p.slot;
            free_slot(&mut st, slot);
            drop(st);
            shutdown(vec![p]);
        }
    }

    /// Frees the slot of a process that is gone (or never started).
    pub fn free(&self, slot: usize) {
        free_slot(&mut self.state(), slot);
    }
}

fn free_slot(st: &mut State, slot: usize) {
    if let Some(u) = st.in_use.get_mut(slot.wrapping_sub(1)) {
        *u = false;
    }
}

/// Closes every stdin first, so the workers wind down in parallel, then waits for them.
fn shutdown(mut procs: Vec<Process>) {
    for p in &mut procs {
        p.close_stdin();
    }
    let until = Instant::now() + SHUTDOWN_GRACE;
    for mut p in procs {
        p.finish(until.saturating_duration_since(Instant::now()));
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        let idle = std::mem::take(&mut self.state().idle);
        shutdown(idle);
    }
}
