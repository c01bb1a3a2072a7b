//! `spotlang check FILE…`: parse and check every file, print every diagnostic.
//!
//! Exit 0 when every file is clean or has warnings only, 1 when any has errors, 2 when a file
//! cannot be read (usage/IO wins over errors, so scripts can tell the two apart).

use crate::plan::compile::{load, read};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Spec files (`.toml` or `.spot`).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Print nothing for clean files.
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn run(args: Args) -> ExitCode {
    let (mut errors, mut io) = (0usize, 0usize);
    for path in &args.files {
        if let Err(f) = read(path) {
            eprint!("{}", f.rendered);
            io += 1;
            continue;
        }
        match load(path) {
            Ok(l) => {
                eprint!("{}", l.warnings);
                if !args.quiet {
                    let d = l.plan.dim();
                    eprintln!(
                        "{}: ok ({} tuned variable{}, {} evaluations)",
                        path.display(),
                        d,
                        if d == 1 { "" } else { "s" },
                        l.plan.budget.fun_evals
                    );
                }
            }
            Err(f) => {
                eprint!("{}", f.rendered);
                if f.io {
                    io += 1;
                } else {
                    errors += 1;
                }
            }
        }
    }
    if io > 0 {
        ExitCode::from(super::EXIT_USAGE)
    } else if errors > 0 {
        ExitCode::from(super::EXIT_ERRORS)
    } else {
        ExitCode::from(super::EXIT_OK)
    }
}
