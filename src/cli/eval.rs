//! `spotlang eval`.

use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Arguments (placeholder until the subcommand is built).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

pub fn run(_args: Args) -> ExitCode {
    super::not_yet("eval")
}
