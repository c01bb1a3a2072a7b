//! A ready `sbatch` script for a spec: one allocation of `workers` tasks in which the driver
//! (`spotlang run --executor slurm`) starts each worker as a job step.

use super::Executor;

/// Everything the script needs besides the plan.
pub struct ScriptArgs<'a> {
    /// The spotlang binary, as the compute nodes see it (absolute).
    pub spotlang: &'a str,
    /// The spec file, absolute or relative to `workdir`.
    pub spec: &'a str,
    /// The run folder, absolute or relative to `workdir`.
    pub out: &'a str,
    /// The folder the job starts in (shared between nodes).
    pub workdir: &'a str,
    /// Number of workers (tasks of the allocation).
    pub workers: usize,
    /// Wall-time limit of the whole job (`--time`), Slurm notation.
    pub time: Option<&'a str>,
}

/// Quotes `s` for a POSIX shell (single quotes, with embedded ones escaped).
pub fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c))
    {
        return s.to_string();
    }
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// The script text for the experiment `experiment` (its name, used for the job's name). Memory
/// is requested per CPU so that `workers` steps of `mem` each fit.
pub fn script(experiment: &str, exec: &Executor, a: &ScriptArgs) -> String {
    let name: String = experiment
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    let mut s = String::from("#!/bin/bash\n");
    s.push_str(&format!("#SBATCH --job-name=spotlang-{name}\n"));
    s.push_str(&format!("#SBATCH --ntasks={}\n", a.workers.max(1)));
    s.push_str(&format!(
        "#SBATCH --cpus-per-task={}\n",
        exec.cpus_per_task.max(1)
    ));
    if let Some(p) = &exec.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(m) = &exec.mem {
        s.push_str(&format!(
            "#SBATCH --mem-per-cpu={}\n",
            per_cpu(m, exec.cpus_per_task.max(1))
        ));
    }
    if let Some(t) = a.time {
        s.push_str(&format!("#SBATCH --time={t}\n"));
    }
    // Slurm opens the output file before the script runs, so it goes where the job starts
    // (the run folder may not exist yet).
    s.push_str(&format!("#SBATCH --output=spotlang-{name}-%j.out\n"));
    s.push_str(&format!(
        "#SBATCH --chdir={}\n\
         # The driver runs here, in the batch step; each of the {} workers is an `srun` job step\n\
         # of this allocation. Submit with `sbatch FILE`; resubmitting resumes the run folder.\n\
         set -euo pipefail\n\
         mkdir -p {}\n\
         exec {} run {} --out {} --executor slurm --jobs {}\n",
        shell_quote(a.workdir),
        a.workers.max(1),
        shell_quote(a.out),
        shell_quote(a.spotlang),
        shell_quote(a.spec),
        shell_quote(a.out),
        a.workers.max(1),
    ));
    s
}

/// `mem` (Slurm notation: a number with an optional K/M/G/T suffix, megabytes without one)
/// divided over `cpus`, in megabytes, rounded up; unparsable text is passed through.
fn per_cpu(mem: &str, cpus: usize) -> String {
    if cpus == 1 {
        return mem.to_string();
    }
    let t = mem.trim();
    let (num, unit) = t.split_at(t.find(|c: char| !c.is_ascii_digit()).unwrap_or(t.len()));
    let Ok(n) = num.parse::<u64>() else {
        return mem.to_string();
    };
    let mb = match unit.to_ascii_uppercase().as_str() {
        "" | "M" => n,
        "K" => n.div_ceil(1024),
        "G" => n * 1024,
        "T" => n * 1024 * 1024,
        _ => return mem.to_string(),
    };
    format!("{}M", mb.div_ceil(cpus as u64))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_and_memory() {
        assert_eq!(shell_quote("runs/ch11"), "runs/ch11");
        assert_eq!(shell_quote("a b"), "'a b'");
        assert_eq!(shell_quote("it's"), "'it'\\''s'");
        assert_eq!(per_cpu("8G", 4), "2048M");
        assert_eq!(per_cpu("8G", 1), "8G");
        assert_eq!(per_cpu("1000", 3), "334M");
        assert_eq!(per_cpu("lots", 2), "lots");
    }
}
