//! Objectives: what a tuning run minimizes.
//!
//! An objective declares a parameter [`Schema`] (so `spotlang check` can validate a spec against
//! it before anything runs) and evaluates natural-scale parameters with a seed. Smaller is better.
//! Objectives never see the tuner's random stream: everything random inside an evaluation must
//! come from the `seed` argument, which is what makes a run reproducible and independent of the
//! number of parallel jobs.

#![warn(missing_docs)]

pub mod command;
pub mod functions;
// The pendulum agent's kernels are being reworked; its docs are checked after that.
#[allow(missing_docs)]
pub mod pendulum;
pub mod schemas;

use crate::plan::Plan;
use crate::value::{Params, Value};
use serde::Serialize;
use std::path::PathBuf;

/// The result of one successful evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// The objective's value, to be minimized.
    pub y: f64,
    /// Extra information kept in the journal (e.g. per-episode returns).
    pub info: Option<serde_json::Value>,
}

impl Evaluation {
    /// An evaluation with a value and nothing else to journal.
    pub fn value(y: f64) -> Evaluation {
        Evaluation { y, info: None }
    }
}

/// Why an evaluation produced no value. Every variant is recorded in the journal with its
/// message; none of them stops a run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// The objective rejected the parameters (missing, wrong type, outside its domain).
    #[error("invalid parameters: {0}")]
    Invalid(String),
    /// The objective ran and failed (an error reply, a crash, garbage output).
    #[error("{0}")]
    Failed(String),
    /// The objective exceeded its time limit and was stopped.
    #[error("timed out after {0} s")]
    Timeout(f64),
    /// The objective panicked (built-ins) — caught by the executor.
    #[error("panicked: {0}")]
    Panicked(String),
    /// The worker was lost, not at fault: ended from outside (a signal it did not raise, the
    /// scheduler cancelled, preempted or timed out its job, its node failed). The command
    /// objective re-runs such an evaluation up to its retry limit (docs/cluster.md); `why` says
    /// what happened, `reason` is the message it would be journalled with.
    #[error("{reason}")]
    Lost {
        /// The message the evaluation is journalled with.
        reason: String,
        /// What ended the worker, for the retry's log line.
        why: String,
    },
}

/// An objective function. Implementations must be deterministic given `(params, seed)`.
pub trait Objective: Send + Sync {
    /// Evaluates the natural-scale `params`; `seed` makes a noisy objective repeatable.
    fn evaluate(&self, params: &Params, seed: u64) -> Result<Evaluation, EvalError>;
}

/// The kind and natural domain of one parameter an objective accepts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamSchema {
    /// The name a spec's variable must have to feed this parameter.
    pub name: String,
    /// Its type and domain, which the checker holds the spec's bounds against.
    pub kind: ParamKind,
    /// The value the objective uses when the spec leaves the parameter out.
    pub default: Option<Value>,
    /// Whether a spec must provide it (tuned, fixed or relative). Parameters with a default
    /// are never required: the objective falls back to it.
    pub required: bool,
    /// One line for `spotlang schema` and `explain`.
    pub description: String,
}

/// The type of a parameter, with the values it accepts.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ParamKind {
    /// An integer within the domain.
    Integer(Domain),
    /// A real number within the domain.
    Numeric(Domain),
    /// One of the named levels.
    Factor {
        /// The levels, in the objective's order.
        levels: Vec<String>,
    },
}

/// A real interval with open or closed ends; infinite ends mean unbounded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Domain {
    /// Lower end (`−∞`: unbounded below).
    pub lower: f64,
    /// Whether the lower end belongs to the domain.
    pub lower_closed: bool,
    /// Upper end (`∞`: unbounded above).
    pub upper: f64,
    /// Whether the upper end belongs to the domain.
    pub upper_closed: bool,
}

impl Domain {
    /// Every real number.
    pub const REAL: Domain = Domain {
        lower: f64::NEG_INFINITY,
        lower_closed: false,
        upper: f64::INFINITY,
        upper_closed: false,
    };

    /// `[lower, upper]`.
    pub fn closed(lower: f64, upper: f64) -> Domain {
        Domain {
            lower,
            lower_closed: true,
            upper,
            upper_closed: true,
        }
    }

    /// `(lower, upper]`, e.g. gamma in (0, 1].
    pub fn open_closed(lower: f64, upper: f64) -> Domain {
        Domain {
            lower,
            lower_closed: false,
            upper,
            upper_closed: true,
        }
    }

    /// `[lower, ∞)`.
    pub fn at_least(lower: f64) -> Domain {
        Domain {
            lower,
            lower_closed: true,
            ..Domain::REAL
        }
    }

    /// `(0, ∞)`.
    pub fn positive() -> Domain {
        Domain {
            lower: 0.0,
            lower_closed: false,
            ..Domain::REAL
        }
    }

    /// Whether `v` lies in the domain, ends as declared.
    pub fn contains(&self, v: f64) -> bool {
        let lo = if self.lower_closed {
            v >= self.lower
        } else {
            v > self.lower
        };
        let hi = if self.upper_closed {
            v <= self.upper
        } else {
            v < self.upper
        };
        lo && hi
    }
}

impl std::fmt::Display for Domain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let l = if self.lower_closed { '[' } else { '(' };
        let u = if self.upper_closed { ']' } else { ')' };
        let num = |x: f64| {
            if x == f64::INFINITY {
                "∞".to_string()
            } else if x == f64::NEG_INFINITY {
                "−∞".to_string()
            } else {
                format!("{x}")
            }
        };
        write!(f, "{l}{}, {}{u}", num(self.lower), num(self.upper))
    }
}

/// What an objective accepts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Schema {
    /// The objective's registered name.
    pub name: String,
    /// One line on what it computes.
    pub description: String,
    /// Named parameters.
    pub params: Vec<ParamSchema>,
    /// Test functions take `x1` … `xk` with k in `[min, max]`, all of one domain.
    pub vector: Option<VectorParams>,
    /// The `command` objective accepts whatever the spec declares.
    pub open: bool,
}

/// The numbered parameters of a test function: `prefix` 1 … `prefix` k.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VectorParams {
    /// The common name stem (`x`).
    pub prefix: String,
    /// The fewest dimensions the function is defined for.
    pub min: usize,
    /// The most dimensions (`None`: any number).
    pub max: Option<usize>,
    /// The domain every coordinate shares.
    pub domain: Domain,
}

/// Where an objective may put files and find relative paths, at run time.
#[derive(Debug, Clone, Default)]
pub struct Context {
    /// Folder of the spec file: relative command paths are resolved against it.
    pub spec_dir: PathBuf,
    /// Folder for the objective's own logs (e.g. a command's stderr), if any.
    pub log_dir: Option<PathBuf>,
    /// Parallel evaluations the executor will run (worker pools size themselves by it).
    pub jobs: usize,
}

/// Why an objective could not be built for a plan (before any evaluation).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BuildError {
    /// No objective has this name.
    #[error("unknown objective `{0}`")]
    Unknown(String),
    /// The objective exists but cannot run here (`reason` says why).
    #[error("objective `{name}` cannot start: {reason}")]
    Unavailable {
        /// The objective.
        name: String,
        /// Why it cannot start (e.g. a missing program).
        reason: String,
    },
}

/// Names of every built-in objective, in the order `spotlang` lists them.
pub fn names() -> Vec<&'static str> {
    let mut v = functions::NAMES.to_vec();
    v.push(pendulum::NAME);
    v.push(command::NAME);
    v
}

/// The schema of a built-in objective (all of them live in [`schemas`], so the checker's view
/// of what an objective accepts is reviewable in one file).
pub fn schema(name: &str) -> Option<Schema> {
    schemas::schema(name)
}

/// Builds the objective a plan names.
pub fn build(plan: &Plan, ctx: &Context) -> Result<Box<dyn Objective>, BuildError> {
    let name = plan.experiment.objective.as_str();
    if name != command::NAME
        && let Some(worker) = command::builtin_worker(plan, ctx)?
    {
        return Ok(worker);
    }
    if name == pendulum::NAME {
        Ok(Box::new(pendulum::DdpgPendulum))
    } else if name == command::NAME {
        command::build(plan, ctx)
    } else {
        functions::build(name).ok_or_else(|| BuildError::Unknown(name.to_string()))
    }
}

/// Builds a built-in objective by name alone, for `spotlang eval`. `command` needs a spec (its
/// program and protocol) and is refused here.
pub fn build_by_name(name: &str, _ctx: &Context) -> Result<Box<dyn Objective>, BuildError> {
    if name == pendulum::NAME {
        Ok(Box::new(pendulum::DdpgPendulum))
    } else if name == command::NAME {
        Err(BuildError::Unavailable {
            name: name.into(),
            reason: "it needs a spec naming its program; evaluate it with `spotlang run`".into(),
        })
    } else {
        functions::build(name).ok_or_else(|| BuildError::Unknown(name.to_string()))
    }
}

/// Reads a numeric parameter, falling back to the schema's default; for objectives' own use.
pub fn get_f64(params: &Params, name: &str, default: Option<f64>) -> Result<f64, EvalError> {
    match params.get(name) {
        Some(v) => v
            .as_f64()
            .ok_or_else(|| EvalError::Invalid(format!("`{name}` must be a number, got `{v}`"))),
        None => default.ok_or_else(|| EvalError::Invalid(format!("missing parameter `{name}`"))),
    }
}
