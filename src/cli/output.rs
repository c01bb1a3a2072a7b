//! Output that cannot be written is not a crash.
//!
//! `println!` panics when stdout is a closed pipe (`spotlang plan x.toml | head -0`) or a full
//! device. Rather than route every print of every subcommand through a fallible writer,
//! [`guard`] runs the command with a panic hook that recognises exactly these panics (the
//! standard library's "failed printing to stdout/stderr"), keeps them silent, and ends the
//! command: quietly with exit 0 for a closed pipe (the reader wanted no more), and with one
//! line on stderr and exit code 2 for any other write error such as a full disk. Every other
//! panic is reported by the default hook as before. Files already written (a run folder) are
//! complete by then: the summary is printed after the report is on disk.

use super::EXIT_USAGE;
use std::process::ExitCode;

const PREFIXES: [&str; 2] = ["failed printing to stdout: ", "failed printing to stderr: "];

fn print_failure(payload: &(dyn std::any::Any + Send)) -> Option<String> {
    let msg = payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied())?;
    PREFIXES
        .iter()
        .find_map(|p| msg.strip_prefix(p))
        .map(str::to_string)
}

/// Runs `command`, turning a failed print into an orderly exit.
pub fn guard(command: impl FnOnce() -> ExitCode) -> ExitCode {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if print_failure(info.payload()).is_none() {
            default(info);
        }
    }));
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(command)) {
        Ok(code) => code,
        Err(payload) => match print_failure(payload.as_ref()) {
            Some(what) if what.contains("Broken pipe") || what.contains("os error 32") => {
                ExitCode::SUCCESS
            }
            Some(what) => {
                use std::io::Write;
                let _ = writeln!(
                    std::io::stderr(),
                    "spotlang: cannot write the output: {what}"
                );
                ExitCode::from(EXIT_USAGE)
            }
            None => std::panic::resume_unwind(payload),
        },
    }
}
