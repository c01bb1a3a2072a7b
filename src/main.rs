use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    spotlang::cli::output::guard(|| spotlang::cli::run(spotlang::cli::Cli::parse()))
}
