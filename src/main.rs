use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    spotlang::cli::run(spotlang::cli::Cli::parse())
}
