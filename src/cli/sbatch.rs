//! `spotlang sbatch SPEC [--out DIR] [--workers N] [--time T]`: prints a ready `sbatch` script
//! that runs the spec on a Slurm cluster, the driver in the batch step and every worker an
//! `srun` step of the same allocation (docs/cluster.md). Submit it with `sbatch`, or pipe it:
//! `spotlang sbatch spec.toml | sbatch`.

use super::{EXIT_ERRORS, EXIT_OK, EXIT_USAGE};
use crate::executor::sbatch::{ScriptArgs, script};
use crate::executor::{ExecutorKind, valid_time};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The spec file (`.toml` or `.spot`).
    pub spec: PathBuf,
    /// Run folder; default `runs/<experiment name>` beside the current folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Workers (tasks of the allocation); default `control.executor.workers`, then
    /// `control.jobs`, else 1.
    #[arg(long, short = 'n')]
    pub workers: Option<usize>,
    /// Time limit of the whole job, Slurm notation (e.g. `12:00:00`).
    #[arg(long)]
    pub time: Option<String>,
}

pub fn run(args: Args) -> ExitCode {
    let loaded = match crate::frontend::load(&args.spec) {
        Ok(l) => l,
        Err(f) => {
            eprintln!("{}", f.rendered);
            return ExitCode::from(if f.io { EXIT_USAGE } else { EXIT_ERRORS });
        }
    };
    let plan = loaded.plan;
    if let Some(t) = &args.time
        && !valid_time(t)
    {
        eprintln!("spotlang sbatch: --time {t:?} is not a Slurm time (minutes or [D-]HH:MM:SS)");
        return ExitCode::from(EXIT_USAGE);
    }
    let workers = args
        .workers
        .or(plan.control.executor.workers)
        .or(plan.control.jobs)
        .unwrap_or(1);
    if workers == 0 {
        eprintln!("spotlang sbatch: --workers must be at least 1");
        return ExitCode::from(EXIT_USAGE);
    }
    let mut exec = plan.control.executor.clone();
    exec.kind = ExecutorKind::Slurm;
    let cwd = std::env::current_dir().unwrap_or_default();
    let abs = |p: &std::path::Path| {
        std::path::absolute(p)
            .unwrap_or_else(|_| cwd.join(p))
            .display()
            .to_string()
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| super::run::default_dir(&plan));
    let spotlang =
        std::env::current_exe().map_or_else(|_| "spotlang".into(), |p| p.display().to_string());
    let text = script(
        &plan.experiment.name,
        &exec,
        &ScriptArgs {
            spotlang: &spotlang,
            spec: &abs(&args.spec),
            out: &abs(&out),
            workdir: &cwd.display().to_string(),
            workers,
            time: args.time.as_deref(),
        },
    );
    print!("{text}");
    ExitCode::from(EXIT_OK)
}
