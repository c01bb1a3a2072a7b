//! `spotlang explain CODE`: the long explanation of a diagnostic, with a wrong and a fixed
//! example (as `rustc --explain` does).

use crate::diagnostic::{Code, closest};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A diagnostic code, e.g. `spotlang::bounds::inverted` or `bounds::inverted`; `--list`
    /// prints them all.
    #[arg(required_unless_present = "list")]
    pub code: Option<String>,
    /// List every code.
    #[arg(long)]
    pub list: bool,
}

pub fn run(args: Args) -> ExitCode {
    if args.list {
        for c in Code::ALL {
            println!("{c}");
        }
        return ExitCode::from(super::EXIT_OK);
    }
    let code = args.code.unwrap_or_default();
    match Code::parse(&code) {
        Some(c) => {
            println!("{c}\n\n{}", c.explain());
            ExitCode::from(super::EXIT_OK)
        }
        None => {
            let all: Vec<&str> = Code::ALL.iter().map(|c| c.as_str()).collect();
            let guess = closest(&code, all.iter().copied())
                .or_else(|| closest(&format!("spotlang::{code}"), all.iter().copied()));
            match guess {
                Some(g) => eprintln!("unknown diagnostic code `{code}`; did you mean `{g}`?"),
                None => eprintln!(
                    "unknown diagnostic code `{code}`; `spotlang explain --list` lists them"
                ),
            }
            ExitCode::from(super::EXIT_USAGE)
        }
    }
}
