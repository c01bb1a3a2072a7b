//! Plans built in code rather than compiled from a spec: a box-constrained objective over
//! numeric variables `x1..xk`, for the quality benchmark, the engine's tests and programmatic
//! use. Every control starts at the values of the book's Chapter 11 call (EI with a nugget,
//! no re-interpolation, DE with 400·k evaluations, maximin LHD); callers change fields freely
//! and then call [`refresh_budget`].

use crate::plan::{
    Budget, Control, DesignControl, Dimension, Experiment, Imputation, ModelControl,
    OptimizerControl, OptimizerKind, PLAN_VERSION, Plan, Profile, Target, VarType,
};
use crate::transform::Transform;
use indexmap::IndexMap;

/// A plan for `objective` over the box `[lower, upper]` (variables `x1..xk`), noise off,
/// seeds 1, design of 10 points.
pub fn box_plan(objective: &str, lower: &[f64], upper: &[f64], fun_evals: usize) -> Plan {
    let k = lower.len();
    let dimensions = lower
        .iter()
        .zip(upper)
        .enumerate()
        .map(|(i, (&l, &u))| Dimension {
            index: i,
            name: format!("x{}", i + 1),
            var_type: VarType::Numeric,
            transform: Transform::Id,
            lower: l,
            upper: u,
            natural_lower: l,
            natural_upper: u,
            levels: Vec::new(),
            default: None,
        })
        .collect();
    let mut plan = Plan {
        version: PLAN_VERSION,
        experiment: Experiment {
            name: objective.to_string(),
            objective: objective.to_string(),
            command: None,
        },
        dimensions,
        fixed: IndexMap::new(),
        relative: Vec::new(),
        control: Control {
            profile: Profile::Spot,
            fun_evals,
            noise: false,
            replicates: 1,
            seed_spot: 1,
            seed_fun: 1,
            max_time: None,
            plots: false,
            jobs: None,
            batch: 1,
            design: DesignControl::default(),
            // The Chapter 11 call: EI without re-interpolation, DE with 400 · dim evaluations.
            model: ModelControl {
                target: Target::Ei,
                reinterpolate: false,
                ..ModelControl::default()
            },
            optimizer: OptimizerControl {
                fun_evals: 400 * k.max(1),
                population: (10 * k).max(4),
                ..OptimizerControl::spot(OptimizerKind::De, k)
            },
            imputation: Imputation::default(),
            stop_after_failures: None,
            executor: Default::default(),
            warm_start: Vec::new(),
        },
        budget: Budget::default(),
        validation: None,
        deviations: Vec::new(),
    };
    refresh_budget(&mut plan);
    plan
}

/// Recomputes `plan.budget` from the controls ([`Budget::of`], as the front end does).
pub fn refresh_budget(plan: &mut Plan) {
    plan.budget = Budget::of(plan);
}
