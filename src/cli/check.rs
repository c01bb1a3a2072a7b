//! `spotlang check FILE…`: parse and check every file, print every diagnostic.
//!
//! Exit 0 when every file is clean or has warnings only, 1 when any has errors, 2 when a file
//! cannot be read (usage/IO wins over errors, so scripts can tell the two apart).

use crate::diagnostic::{self as d, Diag};
use crate::frontend::{color, load, read};
use crate::objective::command::{PreflightKey, preflight};
use crate::plan::Plan;
use crate::syntax::{Format, Span};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The folder relative paths of a spec are resolved against: its parent, `.` for a bare file
/// name (whose parent is the empty path).
pub fn spec_folder(spec: &Path) -> PathBuf {
    match spec.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// For a `command` objective: the diagnostic saying why its program or working folder cannot
/// be used, labelled at the spec's `command` (or `cwd`) value. Looks at the file system only.
pub fn command_problem(plan: &Plan, spec: &Path, src: &str) -> Option<Diag> {
    let cmd = plan.experiment.command.as_ref()?;
    let problem = preflight(cmd, &spec_folder(spec)).err()?;
    let (key, what) = match problem.key {
        PreflightKey::Command => ("command", "program"),
        PreflightKey::Cwd => ("cwd", "working folder"),
    };
    let span = Format::from_path(spec)
        .and_then(|f| crate::syntax::parse(src, f).0)
        .and_then(|doc| {
            let t = doc.root.get("objective")?.as_table()?;
            let node = t.get(key)?;
            Some(match (key, &node.kind) {
                ("command", crate::syntax::NodeKind::Array(a)) if !a.is_empty() => a[0].span,
                _ => node.span,
            })
        })
        .unwrap_or_else(|| Span::new(0, 0));
    Some(d::command_unrunnable(span, what, &problem.reason))
}

/// [`command_problem`], rendered for stderr.
pub fn render_command_problem(plan: &Plan, spec: &Path, src: &str) -> Option<String> {
    let diag = command_problem(plan, spec, src)?;
    Some(d::render(
        &[diag],
        &spec.display().to_string(),
        src,
        color(),
    ))
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OutputFormat {
    Text,
    Json,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Spec files (`.toml` or `.spot`).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Print nothing for clean files.
    #[arg(short, long)]
    pub quiet: bool,
    /// `text`: rendered diagnostics on stderr; `json`: one JSON document on stdout (for
    /// editors and CI) with every diagnostic's code, level, message, labels and help.
    #[arg(long, value_enum, default_value = "text")]
    pub format: OutputFormat,
}

/// 1-based line and column (in characters) of a byte offset.
fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(src.len());
    let before = src.get(..offset).unwrap_or(src);
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn diag_json(d: &Diag, src: &str) -> serde_json::Value {
    let labels: Vec<serde_json::Value> = d
        .labels
        .iter()
        .map(|l| {
            let (line, column) = line_col(src, l.span.start);
            let (end_line, end_column) = line_col(src, l.span.end);
            serde_json::json!({
                "start": l.span.start, "end": l.span.end,
                "line": line, "column": column,
                "end_line": end_line, "end_column": end_column,
                "text": l.text,
            })
        })
        .collect();
    serde_json::json!({
        "code": d.code.as_str(),
        "level": if d.is_error() { "error" } else { "warning" },
        "message": d.message,
        "labels": labels,
        "help": d.help,
    })
}

/// Every diagnostic of one file (the command and warm-start checks included), whether it
/// could be read, and each warm-start source's `{source, evaluations, used}`.
fn diagnose(path: &Path) -> (Vec<Diag>, String, bool, Vec<serde_json::Value>) {
    let Ok((src, format)) = read(path) else {
        let why = std::fs::read_to_string(path)
            .err()
            .map_or("unknown extension (use .toml or .spot)".to_string(), |e| {
                e.to_string()
            });
        let name = path.display().to_string();
        let d = if Format::from_path(path).is_none() {
            d::unknown_extension(&name)
        } else {
            d::unreadable(&name, &why)
        };
        return (vec![d], String::new(), false, Vec::new());
    };
    let out = crate::frontend::compile_str(&src, format);
    let mut diags = out.diags;
    if let Some(plan) = &out.plan
        && let Some(problem) = command_problem(plan, path, &src)
    {
        diags.push(problem);
    }
    let mut sources = Vec::new();
    if let Some(plan) = &out.plan {
        let warm = super::warm::resolve(plan, &spec_folder(path), &src, Some(format));
        for (source, _, total, used) in &warm.sources {
            sources.push(serde_json::json!({
                "source": source, "evaluations": total, "used": used.len(),
            }));
        }
        diags.extend(warm.diags);
    }
    (diags, src, true, sources)
}

fn run_json(args: &Args) -> ExitCode {
    let (mut errors, mut io) = (0usize, 0usize);
    let mut files = Vec::new();
    for path in &args.files {
        let (diags, src, readable, warm) = diagnose(path);
        let has_errors = diags.iter().any(Diag::is_error);
        if !readable {
            io += 1;
        } else if has_errors {
            errors += 1;
        }
        files.push(serde_json::json!({
            "file": path.display().to_string(),
            "ok": readable && !has_errors,
            "diagnostics": diags.iter().map(|d| diag_json(d, &src)).collect::<Vec<_>>(),
            "warm_start": warm,
        }));
    }
    let doc = serde_json::json!({ "files": files });
    println!(
        "{}",
        serde_json::to_string_pretty(&doc).unwrap_or_else(|_| "{}".into())
    );
    exit(io, errors)
}

fn exit(io: usize, errors: usize) -> ExitCode {
    if io > 0 {
        ExitCode::from(super::EXIT_USAGE)
    } else if errors > 0 {
        ExitCode::from(super::EXIT_ERRORS)
    } else {
        ExitCode::from(super::EXIT_OK)
    }
}

pub fn run(args: Args) -> ExitCode {
    if args.format == OutputFormat::Json {
        return run_json(&args);
    }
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
                if let Some(rendered) = render_command_problem(&l.plan, path, &l.source) {
                    eprint!("{rendered}");
                    errors += 1;
                    continue;
                }
                let warm = super::warm::resolve(
                    &l.plan,
                    &spec_folder(path),
                    &l.source,
                    Format::from_path(path),
                );
                let name = path.display().to_string();
                if let Some(rendered) = super::warm::render(&warm, &name, &l.source) {
                    eprint!("{rendered}");
                }
                if warm.has_errors() {
                    errors += 1;
                    continue;
                }
                if !args.quiet {
                    for line in warm.summary_lines() {
                        eprintln!("{}: {line}", path.display());
                    }
                }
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
    exit(io, errors)
}
