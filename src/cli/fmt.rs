//! `spotlang fmt FILE [--to spot|toml] [--check | --in-place | -o OUT]`: canonical
//! formatting, and conversion between the two forms. Comments are carried along (moved above
//! their parent where the target form cannot hold them in place). The spec must parse; it
//! need not check (formatting a spec with, say, a default out of bounds is how one fixes it).

use crate::frontend::{color, read};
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
    #[arg(short, long, conflicts_with_all = ["check", "in_place"])]
    pub output: Option<PathBuf>,
    /// Change nothing; exit 1 (naming the file) when it is not formatted canonically.
    #[arg(long, conflicts_with_all = ["in_place", "to"])]
    pub check: bool,
    /// Rewrite the file in place (in its own form).
    #[arg(short, long, conflicts_with = "to")]
    pub in_place: bool,
}

/// Formats `src` into `to`; `Err` holds the rendered diagnostics or the reason. Only syntax
/// errors stop it: the checker's findings are for `spotlang check`.
pub fn format_source(
    name: &str,
    src: &str,
    from: Format,
    to: Format,
    color: bool,
) -> Result<String, String> {
    let (doc, diags) = crate::syntax::parse(src, from);
    if diags.iter().any(crate::diagnostic::Diag::is_error) {
        return Err(crate::diagnostic::render(&diags, name, src, color));
    }
    let doc = doc.ok_or("the spec did not parse")?;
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
    let name = args.file.display().to_string();
    match format_source(&name, &src, from, to, color()) {
        Ok(text) if args.check => {
            if text == src {
                ExitCode::from(super::EXIT_OK)
            } else {
                eprintln!("{name}: not formatted (`spotlang fmt --in-place {name}` formats it)");
                ExitCode::from(super::EXIT_ERRORS)
            }
        }
        Ok(text) => {
            let target = if args.in_place {
                Some(&args.file)
            } else {
                args.output.as_ref()
            };
            match target {
                Some(path) => {
                    if args.in_place && text == src {
                        return ExitCode::from(super::EXIT_OK);
                    }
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
