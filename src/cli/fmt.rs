//! `spotlang fmt FILE [--to spot|toml]`: canonical formatting, and conversion between the two
//! forms. Comments are carried along (moved above their parent where the target form cannot
//! hold them in place). The spec must check without errors: formatting never guesses.

use crate::plan::compile::{color, compile_str, read};
use crate::syntax::Format;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Target {
    Spot,
    Toml,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The spec file.
    pub file: PathBuf,
    /// Output form; defaults to the file's own.
    #[arg(long)]
    pub to: Option<Target>,
    /// Write the result to this file instead of standard output.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// Formats `src` into `to`; `Err` holds the rendered diagnostics or the reason.
pub fn format_source(
    name: &str,
    src: &str,
    from: Format,
    to: Format,
    color: bool,
) -> Result<String, String> {
    let out = compile_str(src, from);
    if out.has_errors() {
        return Err(crate::diagnostic::render(&out.diags, name, src, color));
    }
    let doc = out.doc.ok_or("the spec did not parse")?;
    match to {
        Format::Toml => crate::syntax::print::to_toml(&doc),
        Format::Spot => crate::syntax::print::to_spot(&doc),
    }
    .map_err(|e| format!("{name}: cannot format: {e}\n"))
}

pub fn run(args: Args) -> ExitCode {
    let (src, from) = match read(&args.file) {
        Ok(x) => x,
        Err(f) => {
            eprint!("{}", f.rendered);
            return ExitCode::from(super::EXIT_USAGE);
        }
    };
    let to = match args.to {
        Some(Target::Spot) => Format::Spot,
        Some(Target::Toml) => Format::Toml,
        None => from,
    };
    match format_source(&args.file.display().to_string(), &src, from, to, color()) {
        Ok(text) => {
            match &args.output {
                Some(path) => {
                    if let Err(e) = std::fs::write(path, text) {
                        eprintln!("cannot write `{}`: {e}", path.display());
                        return ExitCode::from(super::EXIT_USAGE);
                    }
                }
                None => print!("{text}"),
            }
            ExitCode::from(super::EXIT_OK)
        }
        Err(rendered) => {
            eprint!("{rendered}");
            ExitCode::from(super::EXIT_ERRORS)
        }
    }
}
