//! Telling the user how far a run is: a progress bar on a terminal, plain lines otherwise,
//! nothing in tests. The engine only reports facts; how they are shown is decided here.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// Where a run stands after an evaluation finished (or was replayed from the journal).
#[derive(Debug, Clone, PartialEq)]
pub struct Update {
    /// Evaluations in the archive, replayed ones included.
    pub done: usize,
    pub budget: usize,
    /// 0 during the initial design.
    pub iteration: usize,
    /// Best single successful value so far.
    pub best: Option<f64>,
}

/// Receives the run's progress.
pub trait Progress {
    /// After every evaluation.
    fn evaluation(&mut self, u: &Update);
    /// After the initial design and after every iteration.
    fn iteration(&mut self, u: &Update);
    fn finish(&mut self, u: &Update, reason: &str);
}

/// Shows nothing.
#[derive(Debug, Default)]
pub struct Quiet;

impl Progress for Quiet {
    fn evaluation(&mut self, _: &Update) {}
    fn iteration(&mut self, _: &Update) {}
    fn finish(&mut self, _: &Update, _: &str) {}
}

fn best(u: &Update) -> String {
    u.best
        .map_or_else(|| "—".to_string(), |b| format!("{b:.6}"))
}

/// One line on stderr per iteration, for logs and pipes.
#[derive(Debug, Default)]
pub struct Lines;

impl Progress for Lines {
    fn evaluation(&mut self, _: &Update) {}
    fn iteration(&mut self, u: &Update) {
        let what = if u.iteration == 0 {
            "initial design".to_string()
        } else {
            format!("iteration {}", u.iteration)
        };
        eprintln!(
            "spotlang: {what}: {}/{} evaluations, best {}",
            u.done,
            u.budget,
            best(u)
        );
    }
    fn finish(&mut self, u: &Update, reason: &str) {
        eprintln!(
            "spotlang: tuning finished ({reason}): {}/{} evaluations, best {}",
            u.done,
            u.budget,
            best(u)
        );
    }
}

/// An indicatif bar: evaluations done / budget, best so far, ETA.
#[derive(Debug)]
pub struct Bar {
    bar: ProgressBar,
}

impl Bar {
    pub fn new(budget: usize) -> Bar {
        let bar = ProgressBar::new(budget as u64);
        let style = ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} evals · best {msg} · ETA {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style);
        Bar { bar }
    }
}

impl Progress for Bar {
    fn evaluation(&mut self, u: &Update) {
        self.bar.set_position(u.done as u64);
        self.bar.set_message(best(u));
    }
    fn iteration(&mut self, u: &Update) {
        self.evaluation(u);
    }
    fn finish(&mut self, u: &Update, reason: &str) {
        self.evaluation(u);
        self.bar
            .finish_with_message(format!("{} ({reason})", best(u)));
    }
}

/// A bar when stderr is a terminal, plain lines otherwise.
pub fn for_stderr(budget: usize) -> Box<dyn Progress> {
    if std::io::stderr().is_terminal() {
        Box::new(Bar::new(budget))
    } else {
        Box::new(Lines)
    }
}
