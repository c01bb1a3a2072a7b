//! Tables, SVG plots and the HTML report of a run folder.
//!
//! Everything here is a pure function of the folder's `plan.json` and `journal.jsonl`, so
//! `spotlang report DIR` redraws exactly what `spotlang run` wrote.

pub mod csv;
pub mod html;
pub mod plan_text;
// Five one-line fixes in the plots are left to their owner (`cargo clippy --fix` applies them).
#[allow(
    clippy::semicolon_if_nothing_returned,
    clippy::redundant_closure_for_method_calls
)]
pub mod plots;
pub mod summary;
pub mod tables;

use crate::analysis::best;
use crate::analysis::validation::Samples;
use crate::journal::{self, Phase, Record};
use crate::plan::Plan;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("{0}")]
    Io(#[from] std::io::Error),
    #[error("{0}")]
    Invalid(String),
}

/// Reads a run folder's plan and journal.
pub fn load(run_dir: &Path) -> Result<(Plan, Vec<Record>), ReportError> {
    let plan_path = run_dir.join("plan.json");
    let text = std::fs::read_to_string(&plan_path)
        .map_err(|e| ReportError::Invalid(format!("{}: {e}", plan_path.display())))?;
    let plan: Plan = serde_json::from_str(&text)
        .map_err(|e| ReportError::Invalid(format!("{}: {e}", plan_path.display())))?;
    let records = journal::read(&run_dir.join("journal.jsonl"))?;
    Ok((plan, records))
}

/// The text report of a run folder (what `report.txt` holds).
pub fn render_text(run_dir: &Path) -> Result<String, ReportError> {
    let (plan, records) = load(run_dir)?;
    let raises = crate::engine::continuation::read(run_dir)
        .map_err(|e| ReportError::Invalid(e.to_string()))?;
    Ok(tables::report_text(
        &summary::summarize(&plan, &records).with_raises(&raises),
    ))
}

/// The plots of a run: (file name, caption, SVG). Validation plots only when the validation
/// has results.
pub fn plots(
    plan: &Plan,
    records: &[Record],
    summary: &summary::Summary,
) -> Result<Vec<(&'static str, String, String)>, ReportError> {
    let mut out = Vec::new();
    let mut tune: Vec<&Record> = records.iter().filter(|r| r.phase == Phase::Tune).collect();
    tune.sort_by_key(|r| r.eval);
    let steps: Vec<plots::Step> = tune
        .iter()
        .enumerate()
        .map(|(i, r)| plots::Step {
            k: i + 1,
            y: r.y
                .filter(|y| y.is_finite() && r.status == journal::Status::Ok),
        })
        .collect();
    out.push((
        "progress.svg",
        "Progress: every tuning evaluation and the best value so far".to_string(),
        plots::progress(
            &steps,
            plan.budget.initial_evaluations,
            &format!("Tuning progress: {}", plan.experiment.name),
        )?,
    ));
    if let Some(v) = &summary.validation {
        let samples = Samples::from_records(records, &plan.control);
        if !samples.is_empty() {
            let fixed = if v.fixed.is_empty() {
                String::new()
            } else {
                format!(
                    " ({})",
                    v.fixed
                        .iter()
                        .map(|(k, x)| format!("{k} = {x}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            };
            out.push((
                "validation_boxplot.svg",
                "Validation results of the default and the tuned configuration".to_string(),
                plots::validation_boxplot(
                    &samples,
                    &format!("Validation: default vs. tuned{fixed}"),
                )?,
            ));
        }
    }
    let configs = best::configurations(records);
    let by_mean = best::best_by_mean(records, &plan.control);
    let default = plan.default_x().map(|mut d| {
        plan.repair(&mut d);
        d
    });
    out.push((
        "parallel_coordinates.svg",
        "Parallel coordinates of every evaluated configuration, coloured by mean y".to_string(),
        plots::parallel_coordinates(&plots::ParallelInput {
            plan,
            configurations: &configs,
            best: by_mean.as_ref().map(|b| b.x.as_slice()),
            default,
            title: "Evaluated configurations (natural scale)",
        })?,
    ));
    if let Some(t) = summary
        .validation
        .as_ref()
        .and_then(|v| v.table_11_3.as_ref())
    {
        out.push((
            "severity.svg",
            "Severity analysis of default − tuned (left: at the observed mean; right: as a \
             function of the discrepancy)"
                .to_string(),
            plots::severity(&t.comparison, "Severity analysis: default − tuned, paired")?,
        ));
    }
    Ok(out)
}

/// Derives everything a reader wants from `plan.json` and `journal.jsonl` of `run_dir` and
/// writes it: `results.csv`, `summary.json`, `report.txt`, `plots/*.svg`, `report.html`.
/// A pure function of the folder's plan and journal, so `spotlang report DIR` can redo it.
pub fn write_all(run_dir: &Path) -> Result<(), ReportError> {
    let (plan, records) = load(run_dir)?;
    let raises = crate::engine::continuation::read(run_dir)
        .map_err(|e| ReportError::Invalid(e.to_string()))?;
    let summary = summary::summarize(&plan, &records).with_raises(&raises);
    // Written without following links a stranger may have planted in the folder.
    let write = crate::fsio::write_file;
    write(
        &run_dir.join("results.csv"),
        csv::results_csv(&plan, &records).as_bytes(),
    )?;
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| ReportError::Invalid(format!("summary.json: {e}")))?;
    write(&run_dir.join("summary.json"), (json + "\n").as_bytes())?;
    write(
        &run_dir.join("report.txt"),
        tables::report_text(&summary).as_bytes(),
    )?;
    let plots = plots(&plan, &records, &summary)?;
    let dir = run_dir.join("plots");
    crate::fsio::ensure_dir(&dir)?;
    // Plots of an earlier state (e.g. a severity plot before the validation was redone) must
    // not outlive their data.
    for name in [
        "progress.svg",
        "validation_boxplot.svg",
        "parallel_coordinates.svg",
        "severity.svg",
    ] {
        if !plots.iter().any(|(n, _, _)| *n == name) {
            let _ = std::fs::remove_file(dir.join(name));
        }
    }
    for (name, _, svg) in &plots {
        write(&dir.join(name), svg.as_bytes())?;
    }
    write(
        &run_dir.join("report.html"),
        html::report_html(&summary, &plots).as_bytes(),
    )?;
    Ok(())
}
