//! Hand-built run folders for the analysis and report tests: a plan with every kind of
//! variable (numeric, 10^x, 1-10^x, integer, factor) and a journal written record by record,
//! so these tests need neither the front end nor the engine.

use indexmap::IndexMap;
use spotlang::journal::{Phase, Record, Status, Writer};
use spotlang::objective::{EvalError, Evaluation, Objective};
use spotlang::plan::*;
use spotlang::transform::Transform;
use spotlang::value::{Params, Value};
use std::path::Path;

fn dim(
    index: usize,
    name: &str,
    var_type: VarType,
    transform: Transform,
    (lower, upper): (f64, f64),
    levels: Vec<Value>,
    default: Option<f64>,
) -> Dimension {
    let (natural_lower, natural_upper) = if var_type == VarType::Factor {
        (lower, upper)
    } else {
        transform.natural_bounds(lower, upper)
    };
    let mut d = Dimension {
        index,
        name: name.to_string(),
        var_type,
        transform,
        lower,
        upper,
        natural_lower,
        natural_upper,
        levels,
        default: None,
    };
    d.default = default.map(|t| DefaultValue {
        tuning: t,
        natural: d.decode(t),
    });
    d
}

/// Five tuned variables (one of each kind), `episodes` fixed at 50 (100 in validation).
pub fn plan(with_validation: bool) -> Plan {
    let dimensions = vec![
        dim(
            0,
            "x1",
            VarType::Numeric,
            Transform::Id,
            (-5.0, 10.0),
            vec![],
            Some(0.0),
        ),
        dim(
            1,
            "lr",
            VarType::Numeric,
            Transform::Pow10,
            (-5.0, -1.0),
            vec![],
            Some(-3.0),
        ),
        dim(
            2,
            "gamma",
            VarType::Numeric,
            Transform::OneMinusPow10,
            (-4.0, -0.3),
            vec![],
            Some(-2.0),
        ),
        dim(
            3,
            "units",
            VarType::Integer,
            Transform::Id,
            (8.0, 256.0),
            vec![],
            Some(64.0),
        ),
        dim(
            4,
            "act",
            VarType::Factor,
            Transform::Id,
            (1.0, 3.0),
            ["relu", "swish", "sigmoid"]
                .iter()
                .map(|s| Value::Str(s.to_string()))
                .collect(),
            Some(1.0),
        ),
    ];
    let mut fixed = IndexMap::new();
    fixed.insert("episodes".to_string(), Value::Int(50));
    let mut vfixed = IndexMap::new();
    vfixed.insert("episodes".to_string(), Value::Int(100));
    // Every control not set here is box_plan's (the Chapter 11 call's).
    let mut plan = spotlang::engine::box_plan("test", &[], &[], 12);
    plan.experiment.name = "hand-made".to_string();
    plan.dimensions = dimensions;
    plan.fixed = fixed;
    let c = &mut plan.control;
    (c.noise, c.replicates, c.seed_spot, c.plots) = (true, 2, 7, true);
    (c.design.size, c.design.replicates) = (4, 2);
    (c.optimizer.fun_evals, c.optimizer.population) = (100, 50);
    plan.validation = with_validation.then(|| Validation {
        replicates: 6,
        fixed: vfixed,
        seed_start: 13,
        severity: Severity {
            alpha: 0.05,
            beta: 0.2,
            delta: Some(1.0),
        },
    });
    spotlang::engine::refresh_budget(&mut plan);
    plan
}

/// Deterministic and cheap: (x1 − 2)² + seed- and episode-dependent terms; fails for
/// `act = sigmoid` with seed 2, panics never.
pub struct Toy;

impl Objective for Toy {
    fn evaluate(&self, p: &Params, seed: u64) -> Result<Evaluation, EvalError> {
        let x1 = p["x1"].as_f64().unwrap_or(0.0);
        let episodes = p["episodes"].as_f64().unwrap_or(0.0);
        if p["act"].as_str() == Some("sigmoid") && seed == 2 {
            return Err(EvalError::Failed("sigmoid diverged".to_string()));
        }
        // Shared by all configurations with the same seed, plus a configuration-specific part,
        // so paired differences vary.
        let noise =
            ((seed * 7919) % 13) as f64 / 13.0 - 0.5 + 0.8 * (seed as f64 * (x1 + 1.3)).sin();
        Ok(Evaluation::value(
            (x1 - 2.0).powi(2) + noise + episodes / 1000.0,
        ))
    }
}

/// The tuning journal of a small run: 4 configurations × 2 replicates (seeds 1, 2), then two
/// sequential points (one re-proposed, seed 3). Evaluated with [`Toy`].
pub fn tune_records(plan: &Plan) -> Vec<Record> {
    let xs: Vec<[f64; 5]> = vec![
        [-4.0, -4.5, -3.5, 16.0, 3.0],
        [1.0, -2.0, -1.0, 100.0, 2.0],
        [6.0, -3.0, -2.5, 200.0, 1.0],
        [9.0, -1.5, -0.5, 40.0, 3.0],
    ];
    let mut jobs: Vec<(usize, [f64; 5], u64)> = Vec::new();
    for r in 0..2u64 {
        for x in &xs {
            jobs.push((0, *x, 1 + r));
        }
    }
    jobs.push((1, [2.2, -2.5, -1.2, 90.0, 2.0], 1));
    jobs.push((1, [2.2, -2.5, -1.2, 90.0, 2.0], 2));
    jobs.push((2, [1.0, -2.0, -1.0, 100.0, 2.0], 3));
    jobs.push((3, [1.9, -2.2, -1.1, 96.0, 2.0], 1));
    jobs.iter()
        .enumerate()
        .map(|(eval, (iteration, x, seed))| {
            let params = plan.params(x, None).expect("x has the plan's length");
            let out = Toy.evaluate(&params, *seed);
            Record {
                eval,
                phase: Phase::Tune,
                iteration: *iteration,
                config: None,
                x: x.to_vec(),
                params,
                seed: *seed,
                y: out.as_ref().ok().map(|e| e.y),
                status: if out.is_ok() {
                    Status::Ok
                } else {
                    Status::Failed
                },
                error: out.err().map(|e| e.to_string()),
                seconds: 0.01,
                info: None,
            }
        })
        .collect()
}

/// Writes `plan.json` and a journal of `records` into `dir`.
pub fn write(dir: &Path, plan: &Plan, records: &[Record]) {
    std::fs::write(
        dir.join("plan.json"),
        serde_json::to_string_pretty(plan).expect("a plan serializes"),
    )
    .expect("tempdir is writable");
    let mut w = Writer::open(&dir.join("journal.jsonl")).expect("tempdir is writable");
    for r in records {
        w.append(r).expect("tempdir is writable");
    }
}
