//! Telling the user how far a run is: a progress bar on a terminal, plain lines otherwise,
//! nothing in tests. The engine only reports facts; how they are shown is decided here.
//!
//! Also the interrupt flag: `spotlang run` sets it on Ctrl-C ([`interrupt`]); the engine then
//! starts no further evaluation, lets the running ones finish, and ends the session as
//! `interrupted`.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Asks the running session to stop after its running evaluations (async-signal-safe).
pub fn interrupt() {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Whether [`interrupt`] was called in this process.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// Where a run stands after an evaluation finished (or was replayed from the journal).
#[derive(Debug, Clone, PartialEq)]
pub struct Update {
    /// Evaluations finished, replayed ones included.
    pub done: usize,
    /// The run's total evaluations (`control.fun_evals`).
    pub budget: usize,
    /// 0 during the initial design.
    pub iteration: usize,
    /// Best single successful value so far.
    pub best: Option<f64>,
    /// Evaluations taken from the journal so far (not run in this session).
    pub replayed: usize,
}

/// Receives the run's progress.
pub trait Progress {
    /// After every evaluation; `y` is its value (`None`: failed, or replayed).
    fn evaluation(&mut self, u: &Update);
    /// After an evaluation failed, with the reason journalled for it.
    fn failure(&mut self, _u: &Update, _eval: usize, _reason: &str) {}
    /// After the initial design and after every iteration.
    fn iteration(&mut self, u: &Update);
    /// Once tuning ended, with why (`budget exhausted`).
    fn finish(&mut self, u: &Update, reason: &str);
    /// True for [`Quiet`]: what follows tuning (validation) stays silent too.
    fn is_quiet(&self) -> bool {
        false
    }
}

/// Shows nothing.
#[derive(Debug, Default)]
pub struct Quiet;

impl Progress for Quiet {
    fn evaluation(&mut self, _: &Update) {}
    fn iteration(&mut self, _: &Update) {}
    fn finish(&mut self, _: &Update, _: &str) {}
    fn is_quiet(&self) -> bool {
        true
    }
}

/// A number for reading: six significant digits at most (full precision is in the journal).
pub fn short(y: f64) -> String {
    crate::numfmt::fmt_num(y)
}

fn best(u: &Update) -> String {
    u.best.map_or_else(|| "—".to_string(), short)
}

fn phase(u: &Update) -> String {
    if u.iteration == 0 {
        "initial design".to_string()
    } else {
        format!("iteration {}", u.iteration)
    }
}

/// The remaining time at the average pace of this session's evaluations so far.
#[derive(Debug, Default)]
struct Pace {
    start: Option<(Instant, usize)>,
}

impl Pace {
    fn eta(&mut self, u: &Update) -> Option<String> {
        let fresh = u.done.saturating_sub(u.replayed);
        let (t0, f0) = *self.start.get_or_insert((Instant::now(), fresh));
        let run = fresh.saturating_sub(f0);
        if run == 0 || u.done >= u.budget {
            return None;
        }
        let per = t0.elapsed().as_secs_f64() / run as f64;
        let left = per * (u.budget - u.done) as f64;
        Some(duration(left))
    }
}

fn duration(s: f64) -> String {
    let s = s.round() as u64;
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, (s % 3600) / 60)
    } else if s >= 60 {
        format!("{}m{:02}s", s / 60, s % 60)
    } else {
        format!("{s}s")
    }
}

/// One line on stderr per evaluation run in this session (replayed ones are summed up in one
/// line), each failure with its reason, and the end of tuning; for logs and pipes.
#[derive(Debug, Default)]
pub struct Lines {
    pace: Pace,
    replay_told: bool,
}

impl Progress for Lines {
    fn evaluation(&mut self, u: &Update) {
        if u.done <= u.replayed {
            return;
        }
        if u.replayed > 0 && !self.replay_told {
            self.replay_told = true;
            eprintln!(
                "spotlang: {} evaluations taken from the journal",
                u.replayed
            );
        }
        let eta = self
            .pace
            .eta(u)
            .map(|e| format!(", about {e} left"))
            .unwrap_or_default();
        eprintln!(
            "spotlang: {}/{} evaluations ({}), best {}{eta}",
            u.done,
            u.budget,
            phase(u),
            best(u)
        );
    }
    fn failure(&mut self, u: &Update, eval: usize, reason: &str) {
        eprintln!(
            "spotlang: evaluation {} failed ({}): {reason}",
            eval + 1,
            phase(u)
        );
    }
    fn iteration(&mut self, _: &Update) {}
    fn finish(&mut self, u: &Update, reason: &str) {
        eprintln!(
            "spotlang: tuning ended ({reason}): {}/{} evaluations, best {}",
            u.done,
            u.budget,
            best(u)
        );
    }
}

/// An indicatif bar: evaluations done / budget, phase, best so far, time left.
#[derive(Debug)]
pub struct Bar {
    bar: ProgressBar,
    pace: Pace,
}

impl Bar {
    /// A bar for a run of `budget` evaluations, drawn on stderr.
    pub fn new(budget: usize) -> Bar {
        let bar = ProgressBar::new(budget as u64);
        let style = ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} evals · {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style);
        Bar {
            bar,
            pace: Pace::default(),
        }
    }
}

impl Progress for Bar {
    fn evaluation(&mut self, u: &Update) {
        let eta = if u.done > u.replayed {
            self.pace.eta(u).map(|e| format!(" · {e} left"))
        } else {
            None
        };
        self.bar.set_message(format!(
            "{} · best {}{}",
            phase(u),
            best(u),
            eta.unwrap_or_default()
        ));
        // After the message, so a throttled redraw never shows a new count with an old phase.
        self.bar.set_position(u.done as u64);
    }
    fn failure(&mut self, u: &Update, eval: usize, reason: &str) {
        self.bar.println(format!(
            "evaluation {} failed ({}): {reason}",
            eval + 1,
            phase(u)
        ));
    }
    fn iteration(&mut self, u: &Update) {
        self.evaluation(u);
    }
    fn finish(&mut self, u: &Update, reason: &str) {
        self.bar.set_position(u.done as u64);
        self.bar
            .finish_with_message(format!("best {} ({reason})", best(u)));
    }
}

/// A bar when stderr is a terminal, plain lines otherwise.
pub fn for_stderr(budget: usize) -> Box<dyn Progress> {
    if std::io::stderr().is_terminal() {
        Box::new(Bar::new(budget))
    } else {
        Box::new(Lines::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_read_well() {
        assert_eq!(duration(42.4), "42s");
        assert_eq!(duration(125.0), "2m05s");
        assert_eq!(duration(7322.0), "2h02m");
    }
}
