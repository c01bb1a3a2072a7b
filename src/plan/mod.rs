//! The compiled experiment: plain data, fully resolved, with every default filled in.
//!
//! A [`Plan`] is what `spotlang plan` prints, what the snapshot tests pin, and the only thing
//! the engine reads. It holds no source text, no spans and no path of the spec file, so the
//! TOML and `.spot` forms of one experiment compile to byte-identical JSON.
//!
//! Construction is the front end's job (`crate::frontend`); this module defines the data
//! and the one piece of behaviour every later stage needs: decoding a tuning-scale point into
//! the natural-scale parameters an objective receives.

#![warn(missing_docs)]

pub mod deviation;
mod names;

use crate::expr::Expr;
use crate::transform::Transform;
use crate::value::{Params, Value};
use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

/// Version of the plan format; bump it when a field changes meaning.
pub const PLAN_VERSION: u32 = 1;

/// A compiled experiment: everything a run needs, and nothing of the spec's text.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The plan format's version, [`PLAN_VERSION`] when written, so a reader can tell formats apart.
    pub version: u32,
    /// What is tuned: the experiment's name and its objective.
    pub experiment: Experiment,
    /// Tuned variables in declaration order; `dimensions[i].index == i`.
    pub dimensions: Vec<Dimension>,
    /// Fixed variables (natural scale), in declaration order.
    pub fixed: IndexMap<String, Value>,
    /// Relative variables, evaluated in this (dependency-sorted) order after tuned and fixed.
    pub relative: Vec<RelVar>,
    /// How the SPOT loop runs, every default filled in.
    pub control: Control,
    /// Where the evaluations of `control.fun_evals` go, derived by [`Budget::of`].
    pub budget: Budget,
    /// The confirmation runs after tuning, when the spec asks for them.
    pub validation: Option<Validation>,
    /// Deliberate deviations from the reference SPOT behaviour that this plan relies on, one
    /// sentence each, so a reader of a run folder knows what differs from R's SPOT.
    pub deviations: Vec<String>,
}

/// The experiment's identity: the name its run folder shows and the objective it evaluates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Experiment {
    /// The spec's experiment name, shown in reports and the run folder.
    pub name: String,
    /// The objective's registered name (a test function, `pendulum`) or `command`.
    pub objective: String,
    /// Present when `objective = "command"`.
    pub command: Option<CommandSpec>,
}

/// How to run an external objective program (`objective = "command"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CommandSpec {
    /// Program and arguments. Relative paths are resolved against the spec file's folder at
    /// run time (the plan itself stays path-free).
    pub argv: Vec<String>,
    /// Whether one process serves many evaluations or each evaluation starts its own.
    pub mode: CommandMode,
    /// Seconds per evaluation before the program is killed; `None` waits forever.
    pub timeout: Option<f64>,
    /// Environment variables set for the program on top of spotlang's own.
    pub env: IndexMap<String, String>,
    /// Working folder of the program, relative to the spec's folder; `None`: the spec's folder.
    pub cwd: Option<String>,
}

/// How an external objective program is started (`command.mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CommandMode {
    /// One long-lived process answers many requests.
    Worker,
    /// One process per evaluation.
    PerEval,
}

/// The type of a tuned variable, which decides how its coordinate is rounded and decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VarType {
    /// A real number.
    Numeric,
    /// An integer: rounded in the tuning scale before it is transformed.
    Integer,
    /// One of a list of levels, coded 1..=n in the tuning scale.
    Factor,
}

/// One tuned variable: its place in a point, its type and scales, and its default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dimension {
    /// Position of this variable in a tuning-scale point.
    pub index: usize,
    /// The name the objective receives the value under.
    pub name: String,
    /// Numeric, integer or factor.
    #[serde(rename = "type")]
    pub var_type: VarType,
    /// Maps the tuning scale (where the search runs) to the natural scale (what the objective gets).
    pub transform: Transform,
    /// Tuning-scale bounds. For factors: 1 and the number of levels (SPOT's 1-based codes).
    pub lower: f64,
    /// Tuning-scale upper bound (see `lower`).
    pub upper: f64,
    /// Natural-scale image of the bounds, low to high (for factors: the first and last level
    /// are not numbers, so these repeat the codes).
    pub natural_lower: f64,
    /// Natural-scale upper image (see `natural_lower`).
    pub natural_upper: f64,
    /// Factor levels in code order (code 1 is `levels[0]`); empty for other types.
    pub levels: Vec<Value>,
    /// The spec's default value, if it gives one (needed for `include_defaults` and validation).
    pub default: Option<DefaultValue>,
}

/// A default, in both scales: `tuning` is what the design and the surrogate see.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DefaultValue {
    /// The default's tuning-scale coordinate.
    pub tuning: f64,
    /// The default as the spec writes it, the value the objective receives.
    pub natural: Value,
}

/// A relative variable: a value computed from the other variables for every evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RelVar {
    /// The name the objective receives the value under.
    pub name: String,
    /// The expression over tuned and fixed variables (natural scale).
    pub expr: Expr,
    /// Whether to round the result to an integer value.
    pub integer: bool,
}

/// The controls of the SPOT loop (`[control]`), with every default filled in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Control {
    /// Which tuner supplied the defaults of the controls the spec does not set: `spot` (R
    /// SPOT's behaviour) or `default` (the measured-best tuner; docs/engine.md). Plans written
    /// before profiles existed were SPOT's.
    #[serde(default = "Profile::spot")]
    pub profile: Profile,
    /// Total number of objective evaluations, every replicate counted (SPOT `funEvals`).
    pub fun_evals: usize,
    /// Whether the objective is noisy: then new points get `replicates` evaluations with distinct seeds.
    pub noise: bool,
    /// Evaluations of every *new* infill point when `noise` is on.
    pub replicates: usize,
    /// Seed of spotlang's own random choices (design, searches), SPOT's `seedSPOT`.
    pub seed_spot: u64,
    /// Base seed of objective evaluations: the r-th evaluation of a configuration gets
    /// `seed_fun + r - 1`.
    pub seed_fun: u64,
    /// Wall-clock limit of the sequential phase, minutes (SPOT `time$maxTime`).
    pub max_time: Option<f64>,
    /// Whether the report draws its SVG plots.
    pub plots: bool,
    /// Parallel evaluations; `None` means the command line decides (default 1).
    pub jobs: Option<usize>,
    /// Infill points proposed per iteration (1 is SPOT's behaviour).
    pub batch: usize,
    /// The initial design (`control.design`).
    pub design: DesignControl,
    /// The surrogate model (`control.model`).
    pub model: ModelControl,
    /// The search on the surrogate (`control.optimizer`).
    pub optimizer: OptimizerControl,
    /// What the model sees for failed evaluations (`control.imputation`).
    pub imputation: Imputation,
    /// A session whose first this-many evaluations all fail stops (0: never); `None`: the engine's
    /// default, `engine::DEFAULT_STOP_AFTER_FAILURES`. Left out of the JSON when not set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_after_failures: Option<usize>,
    /// Where evaluations run (`control.executor`, docs/cluster.md). Left out of the JSON when
    /// it is the local default, and never part of the fingerprint: it changes no result.
    #[serde(default, skip_serializing_if = "crate::executor::Executor::is_default")]
    pub executor: crate::executor::Executor,
    /// Earlier run folders or journals whose evaluations this run starts from, as the spec
    /// writes them (relative to the spec's folder); docs/engine.md, "Warm start". Left out
    /// of the JSON when empty.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warm_start: Vec<String>,
}

/// The tuner a spec's unset controls come from (`control.profile`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    /// R SPOT's behaviour as spotlang implements it: every default is SPOT's.
    Spot,
    /// The best tuner measured (`benches/quality.rs`): SPOT's loop with EI, a longer DE
    /// search, a Nelder–Mead polish, converged basins set aside, the last evaluations on the
    /// predicted minimum and (noise-free) a tiny nugget. What a spec naming no profile gets.
    Default,
}

impl Profile {
    /// SPOT's profile, as a function for serde's `default` (plans written before profiles).
    pub fn spot() -> Self {
        Profile::Spot
    }
}

/// The initial design: how many configurations, drawn how, evaluated how often.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesignControl {
    /// How the design's points are drawn.
    #[serde(rename = "type")]
    pub kind: DesignKind,
    /// Number of distinct configurations drawn (the defaults, if included, come on top).
    pub size: usize,
    /// Evaluations of each design configuration.
    pub replicates: usize,
    /// Random LHDs tried for the maximin choice.
    pub retries: usize,
    /// Evaluate the spec's default configuration as a start point (SPOT's user `x`).
    pub include_defaults: bool,
}

impl DesignControl {
    /// Distinct configurations of the initial design: `size`, plus the default configuration
    /// when `include_defaults` (the checker refuses that unless every tuned variable has a
    /// default).
    pub fn configs(&self) -> usize {
        self.size + usize::from(self.include_defaults)
    }

    /// Evaluations of the initial design: configurations × replicates.
    pub fn evaluations(&self) -> usize {
        self.configs().saturating_mul(self.replicates)
    }
}

/// SPOT's defaults (`spotControl`), which `profile = "spot"` keeps for every key a spec does not
/// set; the checker reads its defaults from here and from the `Default`s below.
impl Default for DesignControl {
    fn default() -> Self {
        DesignControl {
            kind: DesignKind::Lhd,
            size: 10,
            replicates: 1,
            retries: 10,
            include_defaults: false,
        }
    }
}

/// SPOT's Kriging defaults: target y, a nugget searched in log10 λ ∈ [−6, 0], θ ∈ [1e-4, 100],
/// re-interpolation on, 200 likelihood evaluations per hyperparameter.
impl Default for ModelControl {
    fn default() -> Self {
        ModelControl {
            kind: ModelKind::Kriging,
            target: Target::Y,
            use_lambda: true,
            reinterpolate: true,
            log10_theta: (-4.0, 2.0),
            log10_lambda: (-6.0, 0.0),
            budget_per_parameter: 200,
            exploit_last: 0,
            exploit_jitter: 0.0,
            escape: 0.0,
            group_replicates: false,
            warm_fit: 0.0,
            compress_tail: false,
        }
    }
}

impl OptimizerControl {
    /// SPOT's defaults for a surrogate search of `kind` over `dim` dimensions: one LHD of 100
    /// points, or DE with 200 evaluations, population 10 · dim, F = 0.8, CR = 0.5.
    pub fn spot(kind: OptimizerKind, dim: usize) -> Self {
        OptimizerControl {
            kind,
            fun_evals: match kind {
                OptimizerKind::Lhd => 100,
                OptimizerKind::De => 200,
            },
            population: (10 * dim).max(1),
            f: 0.8,
            cr: 0.5,
            restarts: 1,
            polish: 0,
            multistart: 0,
        }
    }
}

/// SPOT's handleNAsMax with a penalty of 3 sd.
impl Default for Imputation {
    fn default() -> Self {
        Imputation {
            method: ImputeMethod::Max,
            penalty: 3.0,
        }
    }
}

/// How the initial design's points are drawn (`control.design.type`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignKind {
    /// A maximin Latin hypercube (SPOT's `designLHD`), the best of `retries` random ones.
    Lhd,
    /// Independent uniform points (SPOT's `designUniformRandom`).
    Uniform,
}

/// The surrogate model and what its infill search minimizes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelControl {
    /// Which surrogate is fitted.
    #[serde(rename = "type")]
    pub kind: ModelKind,
    /// What the infill search minimizes on the surrogate.
    pub target: Target,
    /// Whether the Kriging model fits a nugget λ (SPOT `useLambda`); off, it interpolates.
    pub use_lambda: bool,
    /// Whether predictions with a nugget are re-interpolated (SPOT `reinterpolate`), so the predicted error at evaluated points is zero again.
    pub reinterpolate: bool,
    /// Search bounds of log10 θ (SPOT: thetaLower 1e-4, thetaUpper 1e2).
    pub log10_theta: (f64, f64),
    /// Search bounds of log10 λ (SPOT: lambdaLower −6, lambdaUpper 0).
    pub log10_lambda: (f64, f64),
    /// Likelihood evaluations per hyperparameter for the MLE (SPOT budgetAlgTheta, 200).
    pub budget_per_parameter: usize,
    /// The iterations that start with at most this many evaluations of the budget left
    /// propose the predicted minimum (target `y`) instead of `target`; 0 (the default, SPOT's
    /// behaviour) never does. Not serialized when 0, so plans without it keep their
    /// fingerprint.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub exploit_last: usize,
    /// GP: the smallest noise variance (of standardized y; without noise the fixed one) of
    /// the fits of the `exploit_last` iterations, in place of the GP's 1e-6 jitter. The
    /// default profile's 1e-10 lets the posterior mean interpolate, so the end game settles
    /// on the best basin's floor, which the 1e-6 jitter blurs (docs/engine.md). 0 (the
    /// default): those fits are the GP's own; not serialized when 0.
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub exploit_jitter: f64,
    /// With target `ei`: when the best expected improvement a search finds is below this
    /// fraction of the observed range of y, the best point's basin is set aside and later
    /// searches look outside it (docs/engine.md). 0 (the default, SPOT's behaviour) never
    /// does; not serialized when 0.
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub escape: f64,
    /// Kriging with a nugget: the evaluations of one configuration enter the fit as one row,
    /// their mean with nugget λ / count, plus their scatter about it, which is the
    /// likelihood of every evaluation at the cost of the distinct points (docs/engine.md).
    /// Off (the default, SPOT's behaviour), every evaluation is a row; not serialized when off.
    #[serde(default, skip_serializing_if = "is_false")]
    pub group_replicates: bool,
    /// Kriging: between full likelihood searches, a fit starts a local search from the
    /// previous fit's hyperparameters; a full search runs again once the rows have grown by
    /// this fraction since the last (docs/engine.md). 0 (the default, SPOT's behaviour):
    /// every fit is a full search; not serialized when 0.
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub warm_fit: f64,
    /// The surrogate is fitted to y with the values above their median compressed
    /// logarithmically (`surrogate::warp`), so a few evaluations orders of magnitude worse
    /// than the rest do not set the model's variance. Off (the default, SPOT's behaviour);
    /// not serialized when off.
    #[serde(default, skip_serializing_if = "is_false")]
    pub compress_tail: bool,
}

/// Warm fits start at this many rows; below it every fit is the full search. A full search
/// costs little there (a 50 × 50 Cholesky is 40 thousand flops), and with few rows the
/// likelihood has several modes the data move between: on YAHPO's lcbench (7-D, up to 50
/// rows) local fits from the previous hyperparameters lost 5 of 8 tasks' medians
/// (docs/engine.md).
pub const WARM_FIT_MIN_ROWS: usize = 50;

/// [`Plan::same_configuration`]'s tolerance for real values, a fraction of the dimension's
/// range: far below the steps the searches mean to take, far above the rounding of a clamp
/// or a transform's round trip.
pub const SAME_CONFIGURATION_TOLERANCE: f64 = 1e-9;

/// The surrogate fitted to the evaluations (`control.model.type`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// SPOT's Kriging: Gaussian correlation, θ per dimension and an optional nugget, fitted by MLE.
    Kriging,
    /// Matérn-5/2 ARD Gaussian process with MAP hyperparameters (`surrogate::gp`).
    Gp,
}

/// What the infill search minimizes on the surrogate (`control.model.target`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// Predicted mean.
    Y,
    /// Predicted standard deviation (maximized: pure exploration).
    S,
    /// Expected improvement, minimized as −log10(EI + tiny).
    Ei,
}

/// The search on the surrogate that proposes infill points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimizerControl {
    /// Which search runs.
    #[serde(rename = "type")]
    pub kind: OptimizerKind,
    /// Surrogate evaluations per search.
    pub fun_evals: usize,
    /// DE population size (SPOT: 10 × dim).
    pub population: usize,
    /// DE weighting factor F.
    pub f: f64,
    /// DE crossover probability CR.
    pub cr: f64,
    /// Independent searches per infill; the best wins (SPOT multiStart).
    pub restarts: usize,
    /// Surrogate evaluations of a Nelder–Mead refinement of the search's best point; 0 (the
    /// default, SPOT's behaviour) skips it. Not serialized when 0, so plans that do not use
    /// it keep their fingerprint.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub polish: usize,
    /// Surrogate evaluations of the second search after DE/LHD (`optim::multistart`):
    /// candidates across the box and around the best evaluated points, then projected
    /// descents that reach faces and corners; 0 (SPOT's behaviour) skips it. Not serialized
    /// when 0, so plans that do not use it keep their fingerprint.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub multistart: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn is_zero_f64(x: &f64) -> bool {
    *x == 0.0
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's skip_serializing_if passes a reference
fn is_false(b: &bool) -> bool {
    !*b
}

/// The search on the surrogate (`control.optimizer.type`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OptimizerKind {
    /// Differential Evolution, DEoptim's local-to-best strategy (SPOT `optimDE`).
    De,
    /// Best of one maximin LHD of `fun_evals` points (SPOT's default `optimLHD`).
    Lhd,
}

/// What the surrogate sees in place of a failed evaluation, so a failure steers the search away.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Imputation {
    /// The statistic of the successful values the penalty is added to.
    pub method: ImputeMethod,
    /// Multiples of the standard deviation added as penalty (SPOT penaltyImputation, 3).
    pub penalty: f64,
}

/// The base of the imputed value for a failed evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImputeMethod {
    /// max(y_ok) + penalty · sd(y_ok) (SPOT handleNAsMax)
    Max,
    /// mean(y_ok) + penalty · sd(y_ok) (SPOT handleNAsMean)
    Mean,
}

/// The budget broken down, so `plan` shows where every evaluation goes before anything runs.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Budget {
    /// Total evaluations, as `control.fun_evals`.
    pub fun_evals: usize,
    /// Distinct configurations of the initial design (defaults included when asked for).
    pub initial_configs: usize,
    /// Evaluations of each initial configuration.
    pub initial_replicates: usize,
    /// initial_configs × initial_replicates.
    pub initial_evaluations: usize,
    /// fun_evals − initial_evaluations.
    pub sequential_evaluations: usize,
    /// Iterations the sequential budget allows when every proposal is a new point
    /// (⌈sequential / (replicates · batch)⌉); re-proposed points make more.
    pub max_iterations: usize,
    /// Evaluations of the validation phase (tuned + default, replicates each).
    pub validation_evaluations: usize,
}

impl Budget {
    /// The one budget formula: the breakdown of `plan.control.fun_evals` for the plan's design,
    /// replicates, batch and validation. The front end and hand-built plans both use it.
    pub fn of(plan: &Plan) -> Budget {
        let c = &plan.control;
        let initial_configs = c.design.configs();
        let initial_evaluations = c.design.evaluations().min(c.fun_evals);
        let sequential = c.fun_evals - initial_evaluations;
        let per_iteration = c.evaluations_per_new_point() * c.batch.max(1);
        Budget {
            fun_evals: c.fun_evals,
            initial_configs,
            initial_replicates: c.design.replicates,
            initial_evaluations,
            sequential_evaluations: sequential,
            max_iterations: sequential.div_ceil(per_iteration),
            validation_evaluations: plan
                .validation
                .as_ref()
                .map_or(0, |v| v.replicates.saturating_mul(2)),
        }
    }
}

/// The validation phase: the tuned and the default configuration rerun on fresh seeds and compared.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Validation {
    /// Runs of each of the two configurations.
    pub replicates: usize,
    /// Fixed-variable overrides for the validation runs (e.g. `max_episodes = 100`).
    pub fixed: IndexMap<String, Value>,
    /// First seed of the validation runs. Replicate i of both configurations uses
    /// `seed_start + i` (common random numbers); tuning seeds are all below it.
    pub seed_start: u64,
    /// The error rates and effect size the comparison is judged with.
    pub severity: Severity,
}

/// The error rates and relevant difference of the validation's comparison (Mayo's severity).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Severity {
    /// Type I error rate of the one-sided test.
    pub alpha: f64,
    /// Type II error rate, which with `delta` gives the sample size the power analysis asks for.
    pub beta: f64,
    /// Relevant difference Δ in units of the objective; `None` derives nothing from power.
    pub delta: Option<f64>,
}

/// Why a point could not be turned into parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecodeError {
    /// The point has `got` coordinates; the plan has `expected` dimensions.
    #[error("expected {expected} coordinates, got {got}")]
    WrongLength {
        /// The plan's dimensions.
        expected: usize,
        /// The point's coordinates.
        got: usize,
    },
    /// A relative variable's expression failed (e.g. division by zero, log of a negative).
    #[error("relative variable `{name}`: {source}")]
    Relative {
        /// The relative variable.
        name: String,
        /// Why its expression failed.
        source: crate::expr::EvalError,
    },
}

impl Control {
    /// Evaluations a configuration is meant to get when it enters the archive: the design's
    /// replicates for a design point, [`Control::evaluations_per_new_point`] for a later one.
    /// The budget can cut the last ones short; the best-by-mean ranking puts those behind every
    /// configuration that got its count (`engine::by_mean`).
    pub fn intended_evaluations(&self, design_point: bool) -> usize {
        if design_point {
            self.design.replicates.max(1)
        } else {
            self.evaluations_per_new_point()
        }
    }

    /// Evaluations a new infill point gets: `replicates` with noise (SPOT's `replicates`), else one.
    pub fn evaluations_per_new_point(&self) -> usize {
        if self.noise {
            self.replicates.max(1)
        } else {
            1
        }
    }
}

impl Plan {
    /// Number of tuned variables (SPOT's `dim`, k).
    pub fn dim(&self) -> usize {
        self.dimensions.len()
    }

    /// Tuning-scale lower and upper bounds, in dimension order.
    pub fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        self.dimensions.iter().map(|d| (d.lower, d.upper)).unzip()
    }

    /// Variable types, in dimension order (what the design, the model and the searches need
    /// to round and compare coordinates).
    pub fn types(&self) -> Vec<VarType> {
        self.dimensions.iter().map(|d| d.var_type).collect()
    }

    /// The default configuration in the tuning scale, if every dimension has a default.
    pub fn default_x(&self) -> Option<Vec<f64>> {
        self.dimensions
            .iter()
            .map(|d| d.default.as_ref().map(|v| v.tuning))
            .collect()
    }

    /// Everything an objective receives for the tuning-scale point `x`: tuned variables decoded
    /// to the natural scale, then the fixed variables (with `overrides` replacing some, as the
    /// validation does), then the relative variables evaluated over all of those.
    pub fn params(
        &self,
        x: &[f64],
        overrides: Option<&IndexMap<String, Value>>,
    ) -> Result<Params, DecodeError> {
        if x.len() != self.dim() {
            return Err(DecodeError::WrongLength {
                expected: self.dim(),
                got: x.len(),
            });
        }
        let mut out = Params::new();
        for (d, &v) in self.dimensions.iter().zip(x) {
            out.insert(d.name.clone(), d.decode(v));
        }
        for (name, v) in &self.fixed {
            let v = overrides.and_then(|o| o.get(name)).unwrap_or(v);
            out.insert(name.clone(), v.clone());
        }
        for r in &self.relative {
            let value = r
                .expr
                .eval(&|n| out.get(n).and_then(Value::as_f64))
                .map_err(|source| DecodeError::Relative {
                    name: r.name.clone(),
                    source,
                })?;
            let value = if r.integer {
                Value::Int(value.round_ties_even() as i64)
            } else {
                Value::Num(value)
            };
            out.insert(r.name.clone(), value);
        }
        Ok(out)
    }

    /// Whether two tuning-scale points give the objective the same configuration: every tuned
    /// variable decodes to the same value, real values counting as the same within 1e-9 of
    /// their dimension's range in the tuning scale. Points that differ only where a transform
    /// rounds (`round(2^x)` at 4.0 and 4.007) or in their last bits are one configuration;
    /// a noise-free objective gives both the same value.
    pub fn same_configuration(&self, a: &[f64], b: &[f64]) -> bool {
        a.len() == self.dim()
            && b.len() == self.dim()
            && self
                .dimensions
                .iter()
                .zip(a.iter().zip(b))
                .all(|(d, (&p, &q))| match (d.decode(p), d.decode(q)) {
                    (Value::Num(_), Value::Num(_)) => {
                        (p - q).abs() <= SAME_CONFIGURATION_TOLERANCE * (d.upper - d.lower)
                    }
                    (u, v) => u == v,
                })
    }

    /// Rounds the integer and factor coordinates of a tuning-scale point in place, as SPOT's
    /// `repairNonNumeric` does (R's round: half to even), and clamps them into the bounds.
    pub fn repair(&self, x: &mut [f64]) {
        for (d, v) in self.dimensions.iter().zip(x.iter_mut()) {
            if d.var_type != VarType::Numeric {
                *v = v.round_ties_even().clamp(d.lower, d.upper);
            }
        }
    }
}

impl Dimension {
    /// Decodes one tuning-scale coordinate into its natural-scale value.
    ///
    /// Integers and factor codes are rounded in the tuning scale first (the space where the type
    /// is declared), then transformed; factor codes index the levels 1-based and are clamped
    /// into range, so no coordinate can produce a missing level.
    pub fn decode(&self, x: f64) -> Value {
        match self.var_type {
            VarType::Numeric => {
                let v = self.transform.apply(x);
                if self.transform.yields_integer() {
                    Value::Int(v as i64)
                } else {
                    Value::Num(v)
                }
            }
            VarType::Integer => {
                let r = x.round_ties_even();
                let v = self.transform.apply(r);
                if self.transform == Transform::Id || self.transform.yields_integer() {
                    Value::Int(v as i64)
                } else {
                    Value::Num(v)
                }
            }
            VarType::Factor => {
                let n = self.levels.len().max(1);
                let code = (x.round_ties_even() as i64).clamp(1, n as i64) as usize;
                self.levels
                    .get(code - 1)
                    .cloned()
                    .unwrap_or(Value::Int(code as i64))
            }
        }
    }
}
