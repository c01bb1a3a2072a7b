//! `summary.json`: the machine-readable result of a run, derived from its plan and journal.
//!
//! The top-level keys (`best_x`, `best_y`, `best_mean`, `evaluations`,
//! `seed_spot`) come first; `validation` holds both samples, the book's Table 11.2 and the
//! statistics of Table 11.3 (absent when the plan has no validation block).

use crate::analysis::best::{self, BestSingle};
use crate::analysis::stats::{self, Comparison, Dist, Options};
use crate::analysis::validation::{self, Samples};
use crate::journal::{Phase, Record, Status};
use crate::plan::Plan;
use crate::value::{Params, Value};
use indexmap::IndexMap;
use serde::Serialize;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub experiment: String,
    pub objective: String,
    /// SPOT's `xbest`: the tuned variables of the best single evaluation, natural scale.
    pub best_x: Option<Params>,
    /// SPOT's `ybest`.
    pub best_y: Option<f64>,
    pub best_mean: Option<BestMeanSummary>,
    /// Tuning evaluations in the journal, failures included.
    pub evaluations: usize,
    pub failures: usize,
    pub budget: usize,
    pub seed_spot: u64,
    pub seed_fun: u64,
    pub best_single: Option<BestSingle>,
    /// Distinct configurations evaluated during tuning.
    pub configurations: usize,
    pub initial_evaluations: usize,
    pub deviations: Vec<String>,
    pub validation: Option<ValidationSummary>,
    /// Evaluations of earlier runs this run started from (`control.warm_start`), outside
    /// `evaluations` and the budget; absent when none.
    #[serde(skip_serializing_if = "is_zero")]
    pub warm_start_evaluations: usize,
    /// The budget raises of the run folder (`budget.jsonl`), oldest first; absent when none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub budget_raises: Vec<BudgetRaise>,
    /// The search space as `spotlang plan` shows it (header row first); for the reports,
    /// not for `summary.json` (the plan is in `plan.json`).
    #[serde(skip)]
    pub search_space: Vec<Vec<String>>,
    /// Factor levels, fixed and relative variables, as text lines.
    #[serde(skip)]
    pub search_space_notes: String,
    /// The controls with SPOT's defaults filled in, as text lines.
    #[serde(skip)]
    pub controls: String,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// One budget raise: when, after how many tuning evaluations, and from what to what.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BudgetRaise {
    pub time: String,
    pub at_evaluations: usize,
    pub from: crate::engine::continuation::Limits,
    pub to: crate::engine::continuation::Limits,
}

impl Summary {
    /// Adds what the run folder records beside its journal: the budget raises.
    pub fn with_raises(mut self, raises: &[crate::engine::continuation::Raise]) -> Summary {
        self.budget_raises = raises
            .iter()
            .map(|r| BudgetRaise {
                time: r.time.clone(),
                at_evaluations: r.at_evaluations,
                from: r.from,
                to: r.to,
            })
            .collect();
        self
    }
}

/// The best configuration by mean over its replicates (D7).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BestMeanSummary {
    /// Tuned variables, natural scale.
    pub x: Params,
    /// Tuning scale, dimension order.
    pub x_tuning: Vec<f64>,
    pub n: usize,
    pub n_failed: usize,
    pub mean: f64,
    pub sd: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValidationSummary {
    pub replicates: usize,
    pub seed_start: u64,
    /// Fixed-variable overrides of the validation runs.
    pub fixed: IndexMap<String, Value>,
    /// Whether every planned validation evaluation is in the journal.
    pub complete: bool,
    /// Results by replicate (`null`: failed or not run), paired by seed.
    pub tuned: Vec<Option<f64>>,
    pub default: Vec<Option<f64>>,
    pub tuned_failures: usize,
    pub default_failures: usize,
    pub table_11_2: Table112,
    /// `null` when fewer than two replicates succeeded for both configurations.
    pub table_11_3: Option<Table113>,
    /// Why Table 11.3 is missing, if it is.
    pub note: Option<String>,
}

/// The book's Table 11.2: each tuned variable's default and tuned value, and the validation
/// results of both configurations.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table112 {
    pub rows: Vec<VariableRow>,
    pub default: ArmStats,
    pub tuned: ArmStats,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariableRow {
    pub variable: String,
    #[serde(rename = "type")]
    pub var_type: String,
    pub transform: String,
    pub default: Option<Value>,
    pub tuned: Value,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmStats {
    /// Successful validation evaluations.
    pub n: usize,
    pub failed: usize,
    pub mean: Option<f64>,
    pub sd: Option<f64>,
}

impl ArmStats {
    fn of(arm: &[Option<f64>], done: usize) -> ArmStats {
        let ok = Samples::ok(arm);
        ArmStats {
            n: ok.len(),
            failed: Samples::failed(arm, done),
            mean: (!ok.is_empty()).then(|| crate::moments::mean(&ok)),
            sd: (ok.len() >= 2).then(|| stats::sd(&ok)),
        }
    }
}

/// The book's Table 11.3: the comparison of default (baseline) and tuned (candidate) on the
/// paired validation results, with the book's statistics and the severity statement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table113 {
    #[serde(flatten)]
    pub comparison: Comparison,
    pub severity_statement: String,
}

/// The tuned variables of a tuning-scale point, natural scale, by name.
pub fn tuned_params(plan: &Plan, x: &[f64]) -> Params {
    plan.dimensions
        .iter()
        .zip(x)
        .map(|(d, &v)| (d.name.clone(), d.decode(v)))
        .collect()
}

fn type_name(plan: &Plan, i: usize) -> String {
    plan.dimensions[i].var_type.name().to_string()
}

/// Everything `summary.json` holds, from the plan and the journal's records.
pub fn summarize(plan: &Plan, records: &[Record]) -> Summary {
    let tune: Vec<&Record> = records.iter().filter(|r| r.phase == Phase::Tune).collect();
    let single = best::best_single(records);
    let by_mean = best::best_by_mean(records, &plan.control);
    let validation = plan
        .validation
        .as_ref()
        .map(|v| validation_summary(plan, v, records, by_mean.as_ref()));
    Summary {
        experiment: plan.experiment.name.clone(),
        objective: plan.experiment.objective.clone(),
        best_x: single.as_ref().map(|b| tuned_params(plan, &b.x)),
        best_y: single.as_ref().map(|b| b.y),
        best_mean: by_mean.as_ref().map(|b| BestMeanSummary {
            x: tuned_params(plan, &b.x),
            x_tuning: b.x.clone(),
            n: b.n,
            n_failed: b.n_failed,
            mean: b.mean,
            sd: b.sd,
        }),
        evaluations: tune.len(),
        failures: tune.iter().filter(|r| r.status == Status::Failed).count(),
        budget: plan.control.fun_evals,
        seed_spot: plan.control.seed_spot,
        seed_fun: plan.control.seed_fun,
        best_single: single,
        configurations: best::configurations(records).len(),
        initial_evaluations: plan.budget.initial_evaluations,
        deviations: plan.deviations.clone(),
        validation,
        warm_start_evaluations: records.iter().filter(|r| r.phase == Phase::Warm).count(),
        budget_raises: Vec::new(),
        search_space: super::plan_text::search_space_rows(plan),
        search_space_notes: {
            let full = super::plan_text::search_space(plan);
            let table_lines = plan.dimensions.len() + 1;
            full.lines()
                .skip(table_lines)
                .map(|l| format!("{l}\n"))
                .collect()
        },
        controls: super::plan_text::controls(plan),
    }
}

fn validation_summary(
    plan: &Plan,
    v: &crate::plan::Validation,
    records: &[Record],
    by_mean: Option<&best::BestMean>,
) -> ValidationSummary {
    let samples = Samples::from_records(records, &plan.control);
    // The tuned configuration as validated (from the validate records), else as it would be.
    let val_x = |config: &str| {
        records
            .iter()
            .find(|r| r.phase == Phase::Validate && r.config.as_deref() == Some(config))
            .map(|r| r.x.clone())
    };
    let tuned_x = by_mean
        .map(|b| b.x.clone())
        .or_else(|| val_x(validation::TUNED));
    let rows = plan
        .dimensions
        .iter()
        .enumerate()
        .map(|(i, d)| VariableRow {
            variable: d.name.clone(),
            var_type: type_name(plan, i),
            transform: d.transform.name().to_string(),
            default: d.default.as_ref().map(|dv| dv.natural.clone()),
            tuned: tuned_x
                .as_ref()
                .and_then(|x| x.get(i))
                .map_or(Value::Str("–".to_string()), |&t| d.decode(t)),
        })
        .collect();
    let (base, cand) = samples.pairs();
    let opts = Options {
        alpha: v.severity.alpha,
        beta: v.severity.beta,
        delta: v.severity.delta,
        dist: Dist::Z,
        paired: true,
    };
    let no_default: Vec<&str> = plan
        .dimensions
        .iter()
        .filter(|d| d.default.is_none())
        .map(|d| d.name.as_str())
        .collect();
    let (table_11_3, note) = if samples.is_empty() && !no_default.is_empty() {
        (
            None,
            Some(format!(
                "the validation cannot run: {} {} no default, so there is no default \
                 configuration to compare with",
                no_default.join(", "),
                if no_default.len() == 1 { "has" } else { "have" }
            )),
        )
    } else if samples.is_empty() {
        (None, Some("the validation has not run yet".to_string()))
    } else {
        match stats::compare(&base, &cand, &opts) {
            Ok(c) => (
                Some(Table113 {
                    severity_statement: c.severity_statement(),
                    comparison: c,
                }),
                None,
            ),
            Err(e) => (
                None,
                Some(format!(
                    "no statistics on {} complete pairs: {e}",
                    base.len()
                )),
            ),
        }
    };
    let complete = samples.tuned_done + samples.default_done >= 2 * v.replicates;
    ValidationSummary {
        replicates: v.replicates,
        seed_start: v.seed_start,
        fixed: v.fixed.clone(),
        complete,
        tuned_failures: Samples::failed(&samples.tuned, samples.tuned_done),
        default_failures: Samples::failed(&samples.default, samples.default_done),
        table_11_2: Table112 {
            rows,
            default: ArmStats::of(&samples.default, samples.default_done),
            tuned: ArmStats::of(&samples.tuned, samples.tuned_done),
        },
        tuned: samples.tuned,
        default: samples.default,
        table_11_3,
        note,
    }
}
