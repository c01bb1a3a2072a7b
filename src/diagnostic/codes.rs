//! The code list: variant => code string, level, explanation (`spotlang explain CODE`); one
//! entry per code, never reused.

use std::fmt;

/// Whether a diagnostic stops compilation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    Error,
    Warning,
}

macro_rules! codes {
    ($( $variant:ident => $code:literal, $level:ident, $explain:literal; )*) => {
        /// Every diagnostic code spotlang emits.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum Code { $( $variant, )* }

        impl Code {
            pub const ALL: &'static [Code] = &[ $( Code::$variant, )* ];

            /// The stable code string, e.g. `spotlang::bounds::inverted`.
            pub fn as_str(self) -> &'static str {
                match self { $( Code::$variant => $code, )* }
            }

            pub fn level(self) -> Level {
                match self { $( Code::$variant => Level::$level, )* }
            }

            /// The long explanation: what is wrong, a wrong example, a fixed example.
            pub fn explain(self) -> &'static str {
                match self { $( Code::$variant => $explain, )* }
            }
        }
    };
}

impl Code {
    /// Looks a code up by its full string or by the part after `spotlang::`.
    pub fn parse(s: &str) -> Option<Code> {
        let s = s.trim();
        let full = if s.starts_with("spotlang::") {
            s.to_string()
        } else {
            format!("spotlang::{s}")
        };
        Code::ALL.iter().copied().find(|c| c.as_str() == full)
    }

    /// The file-name form of the code used by `tests/bad-specs/` (`bounds-inverted`).
    pub fn file_stem(self) -> String {
        self.as_str()
            .trim_start_matches("spotlang::")
            .replace("::", "-")
    }
}

impl fmt::Display for Code {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

codes! {
    SyntaxToml => "spotlang::syntax::toml", Error,
"The file is not valid TOML, so nothing in it could be checked.

Wrong:
    [control]
    fun_evals = = 300

Fixed:
    [control]
    fun_evals = 300
";
    SyntaxSpot => "spotlang::syntax::spot", Error,
"The file does not follow the .spot grammar (grammar/README.md). The label shows where the
parser stopped and what it expected there.

Wrong:
    experiment demo {
      tune x : numeric [0 1]
    }

Fixed:
    experiment demo {
      tune x : numeric [0, 1]
    }
";
    SyntaxExpression => "spotlang::syntax::expression", Error,
"An expression (a relative variable, or a control written over `dim`) does not parse, or
calls a function with the wrong number of arguments.

Wrong:
    [control.design]
    size = \"5 * \"

Fixed:
    [control.design]
    size = \"5 * dim\"
";
    UnknownFunction => "spotlang::syntax::unknown_function", Error,
"An expression calls a function spotlang does not know. Known: round, floor, ceil, abs, sqrt,
log, log10, log2, exp, min, max.

Wrong:
    [relvars]
    minbucket = \"rnd(0.3 * minsplit)\"

Fixed:
    [relvars]
    minbucket = \"round(0.3 * minsplit)\"
";
    FileUnknownExtension => "spotlang::file::unknown_extension", Error,
"spotlang picks the syntax by the file's extension: `.toml` or `.spot`.

Wrong:
    spotlang check experiment.yaml

Fixed:
    mv experiment.yaml experiment.toml   # after converting its content
    spotlang check experiment.toml
";
    FileUnreadable => "spotlang::file::unreadable", Error,
"The spec file could not be read (missing, a directory, no permission, not UTF-8).

Wrong:
    spotlang check spcs/branin.toml

Fixed:
    spotlang check specs/branin.toml
";
    KeyDuplicate => "spotlang::key::duplicate", Error,
"The same key, variable or block is given twice in one table.

Wrong:
    tune x : numeric [0, 1]
    tune x : numeric [0, 2]

Fixed:
    tune x : numeric [0, 2]
";
    KeyUnknown => "spotlang::key::unknown", Error,
"A key is not part of the spec language at that place. The help names the closest known key,
or lists the keys the table accepts.

Wrong:
    [control]
    fun_evls = 300

Fixed:
    [control]
    fun_evals = 300
";
    KeySpotRName => "spotlang::key::spot_r_name", Error,
"The key is the camelCase name R's SPOT uses (funEvals, designControl, useLambda, seedFun, …).
spotlang keys are snake_case and the nested R lists are plain tables (`design`, `model`,
`optimizer`).

Wrong:
    [control]
    funEvals = 300
    designControl = { size = 20 }

Fixed:
    [control]
    fun_evals = 300
    design = { size = 20 }
";
    KeyMissing => "spotlang::key::missing", Error,
"A required key is absent: every spec needs `[experiment]` with `name` and `objective`, and
every tuned variable needs a `type`.

Wrong:
    [experiment]
    name = \"demo\"

Fixed:
    [experiment]
    name = \"demo\"
    objective = \"branin\"
";
    ValueWrongType => "spotlang::value::wrong_type", Error,
"A value has the wrong kind: a string where a number is expected, a number where a boolean
is expected, and so on.

Wrong:
    [control]
    noise = \"yes\"

Fixed:
    [control]
    noise = true
";
    ValueUnknownChoice => "spotlang::value::unknown_choice", Error,
"A key that takes one of a few words got another one (model `target`: y, s, ei; imputation
`method`: max, mean; command `mode`: worker, per-eval; control `profile`: spot, default).

Wrong:
    [control.model]
    target = \"expected_improvement\"

Fixed:
    [control.model]
    target = \"ei\"
";
    ValueOutOfRange => "spotlang::value::out_of_range", Error,
"A number lies outside the range its key allows (e.g. severity alpha in (0, 1), DE's cr in
[0, 1], a command timeout above 0, seeds at least 0).

Wrong:
    [control.optimizer]
    type = \"de\"
    cr = 1.5

Fixed:
    [control.optimizer]
    type = \"de\"
    cr = 0.5
";
    ValueNotPositive => "spotlang::value::not_positive", Error,
"A count (evaluations, replicates, design size, population, …) must be at least 1.

Wrong:
    [control]
    replicates = 0

Fixed:
    [control]
    replicates = 1
";
    ValueNotInteger => "spotlang::value::not_integer", Error,
"A count written as an expression must evaluate to a whole number.

Wrong:
    [control.design]
    size = \"2.5 * dim\"     # 7.5 with three variables

Fixed:
    [control.design]
    size = \"round(2.5 * dim)\"
";
    ObjectiveUnknown => "spotlang::objective::unknown", Error,
"The experiment names an objective spotlang does not have. Built-ins: sphere, branin,
rosenbrock, hartmann6 (and their _noisy variants), ddpg_pendulum, and command (any program).

Wrong:
    [experiment]
    objective = \"brainin\"

Fixed:
    [experiment]
    objective = \"branin\"
";
    TransformUnknown => "spotlang::transform::unknown", Error,
"A tuned variable names a transformation spotlang does not know. Known: id, 10^x, 1-10^x, 2^x,
round(10^x), round(2^x), round(2x), round(2x-1), with SPOTMisc and spotpython aliases
(trans_10pow, trans_1minus10pow, transform_power_10, …).

Wrong:
    [tunevars.lr]
    transform = \"log\"

Fixed:
    [tunevars.lr]
    transform = \"10^x\"
";
    DesignUnknown => "spotlang::design::unknown", Error,
"The initial design type is not known. Known: lhd (SPOT's designLHD, the default) and uniform
(designUniformRandom).

Wrong:
    design = { type = \"sobol\" }

Fixed:
    design = { type = \"lhd\" }
";
    ModelUnknown => "spotlang::model::unknown", Error,
"The surrogate model type is not known. spotlang implements kriging (SPOT's buildKriging) and gp
(a Matérn-5/2 Gaussian process with MAP hyperparameters).

Wrong:
    model = { type = \"random_forest\" }

Fixed:
    model = { type = \"kriging\" }
";
    OptimizerUnknown => "spotlang::optimizer::unknown", Error,
"The optimizer on the surrogate is not known. Known: lhd (SPOT's default optimLHD) and de
(optimDE, Differential Evolution).

Wrong:
    optimizer = { type = \"cmaes\" }

Fixed:
    optimizer = { type = \"de\" }
";
    VarUnknownType => "spotlang::var::unknown_type", Error,
"A tuned variable's type must be integer, numeric or factor (SPOT's three types).

Wrong:
    [tunevars.lr]
    type = \"float\"

Fixed:
    [tunevars.lr]
    type = \"numeric\"
";
    VarNone => "spotlang::var::none", Error,
"The spec tunes nothing: there is no search space to build.

Wrong:
    [experiment]
    name = \"demo\"
    objective = \"sphere\"
    [fixvars]
    x1 = 0

Fixed:
    [tunevars.x1]
    type = \"numeric\"
    lower = -5
    upper = 5
";
    VarInvalidName => "spotlang::var::invalid_name", Error,
"Variable names are identifiers (letters, digits and `_`, not starting with a digit), so that
expressions can refer to them and both syntaxes can write them.

Wrong:
    [tunevars.\"batch size\"]
    type = \"integer\"

Fixed:
    [tunevars.batch_size]
    type = \"integer\"
";
    VarDeclaredTwice => "spotlang::var::declared_twice", Error,
"A name is declared as more than one of tuned, fixed and relative variable; each parameter
gets its value from exactly one place.

Wrong:
    [tunevars.gamma]
    type = \"numeric\"
    lower = -4
    upper = -1
    transform = \"1-10^x\"
    [fixvars]
    gamma = 0.99

Fixed:
    [fixvars]
    gamma = 0.99          # or keep only the tunevars entry
";
    BoundsMissing => "spotlang::bounds::missing", Error,
"Integer and numeric variables need both `lower` and `upper`, in the tuning scale.

Wrong:
    tune x : numeric

Fixed:
    tune x : numeric [-5, 10]
";
    BoundsInverted => "spotlang::bounds::inverted", Error,
"The lower bound must be strictly below the upper bound (in the tuning scale). Equal bounds
describe a constant: make it a fixed variable.

Wrong:
    tune x : numeric [10, -5]

Fixed:
    tune x : numeric [-5, 10]
";
    BoundsFractionalInteger => "spotlang::bounds::fractional_integer", Error,
"An integer variable's bounds must be whole numbers (SPOT rounds integer coordinates, so a
fractional bound would make part of the range unreachable or shift the edge levels).

Wrong:
    tune num_hidden : integer [8.5, 256]

Fixed:
    tune num_hidden : integer [8, 256]
";
    BoundsOutsideDomain => "spotlang::bounds::outside_domain", Error,
"The bounds, mapped through the transformation, give natural values the objective does not
accept. `1-10^x` is decreasing: an upper bound above 0 makes gamma negative.

Wrong:
    tune gamma : numeric [-4, 0.5] via 1-10^x     # gamma down to -2.16

Fixed:
    tune gamma : numeric [-4, -0.3] via 1-10^x    # gamma in [0.4988, 0.9999]
";
    BoundsNaturalScale => "spotlang::bounds::natural_scale", Warning,
"The bounds of a `10^x` or `2^x` variable both lie between 0 and 1, so the objective receives
values between 1 and 10 (or 2). That is almost always a natural-scale range written by
mistake: with a transformation, bounds are exponents.

Wrong:
    tune lr : numeric [0.00001, 0.1] via 10^x     # lr in [1.00002, 1.26]

Fixed:
    tune lr : numeric [-5, -1] via 10^x           # lr in [1e-5, 0.1]
";
    FactorNoLevels => "spotlang::factor::no_levels", Error,
"A factor needs at least one level; its codes 1..L index them.

Wrong:
    [tunevars.activation]
    type = \"factor\"

Fixed:
    [tunevars.activation]
    type = \"factor\"
    levels = [\"relu\", \"swish\", \"sigmoid\"]
";
    FactorDuplicateLevel => "spotlang::factor::duplicate_level", Error,
"A level appears twice: two codes would mean the same value and the design would draw it
twice as often.

Wrong:
    tune activation : factor {relu, swish, relu}

Fixed:
    tune activation : factor {relu, swish}
";
    FactorUnsupportedLevel => "spotlang::factor::unsupported_level", Error,
"The objective declares which levels a factor parameter supports, and this one is not among
them.

Wrong:
    tune activation : factor {relu, tanh}      # ddpg_pendulum: relu, swish, sigmoid

Fixed:
    tune activation : factor {relu, swish, sigmoid}
";
    FactorIgnoredKey => "spotlang::factor::ignored_key", Warning,
"A factor is coded 1..L by its levels; `lower`, `upper` and `transform` do nothing there.

Wrong:
    [tunevars.activation]
    type = \"factor\"
    levels = [\"relu\", \"swish\"]
    lower = 0

Fixed:
    [tunevars.activation]
    type = \"factor\"
    levels = [\"relu\", \"swish\"]
";
    DefaultOutOfBounds => "spotlang::default::out_of_bounds", Error,
"A default is written in the natural scale; mapped back through the transformation it must
lie inside the tuning-scale bounds. The message gives both scales.

Wrong:
    tune critic_lr : numeric [-5, -3] via 10^x default 0.002   # log10(0.002) = -2.7

Fixed:
    tune critic_lr : numeric [-5, -1] via 10^x default 0.002
";
    DefaultNotALevel => "spotlang::default::not_a_level", Error,
"A factor's default must be one of its levels.

Wrong:
    tune activation : factor {relu, swish} default tanh

Fixed:
    tune activation : factor {relu, swish} default relu
";
    DefaultOffGrid => "spotlang::default::off_grid", Error,
"An integer variable takes whole numbers in the tuning scale, so its default must be one of the
values those produce (for `2^x`, a power of two).

Wrong:
    tune units : integer [3, 8] via 2^x default 100

Fixed:
    tune units : integer [3, 8] via 2^x default 128
";
    DefaultSchemaOutside => "spotlang::default::schema_outside", Warning,
"The variable has no `default`, and the objective's own default lies outside the bounds, so
the plan has no default for it (and no default configuration to validate against).

Wrong:
    tune num_hidden : integer [8, 64]          # ddpg_pendulum's default is 256

Fixed:
    tune num_hidden : integer [8, 64] default 64
";
    DesignDefaultsIncomplete => "spotlang::design::defaults_incomplete", Error,
"`include_defaults = true` adds the default configuration to the initial design, which needs a
default for every tuned variable.

Wrong:
    design = { include_defaults = true }       # x2 has no default

Fixed:
    [tunevars.x2]
    default = 1.0
";
    ObjectiveUnknownParam => "spotlang::objective::unknown_param", Error,
"A tuned, fixed or relative variable is not a parameter of the objective. Test functions take
x1 … xk; ddpg_pendulum takes num_hidden, actor_lr, critic_lr, gamma, tau, activation and
max_episodes; `command` accepts any name.

Wrong:
    [fixvars]
    max_episode = 50

Fixed:
    [fixvars]
    max_episodes = 50
";
    ObjectiveMissingParam => "spotlang::objective::missing_param", Error,
"The objective needs a parameter the spec neither tunes nor fixes (branin needs x1 and x2;
vector functions need x1 … xk without gaps).

Wrong:
    objective = \"branin\"       # only x1 declared

Fixed:
    [tunevars.x2]
    type = \"numeric\"
    lower = 0
    upper = 15
";
    ObjectiveKindMismatch => "spotlang::objective::kind_mismatch", Error,
"The variable's type does not fit the objective's parameter: a factor parameter must be tuned as
a factor, an integer parameter as an integer (or numeric with a rounding transform).

Wrong:
    tune activation : numeric [0, 2]

Fixed:
    tune activation : factor {relu, swish, sigmoid}
";
    ObjectiveFixedOutsideDomain => "spotlang::objective::fixed_outside_domain", Error,
"A fixed value (or a validation override) is not one the objective accepts: outside its
domain, fractional for an integer parameter, or not a supported level.

Wrong:
    [fixvars]
    max_episodes = 0

Fixed:
    [fixvars]
    max_episodes = 50
";
    ExprUnknownName => "spotlang::expr::unknown_name", Error,
"An expression uses a name that is not defined there. Relative variables may use tuned, fixed
and other relative variables; controls may use `dim` (the number of tuned variables).

Wrong:
    [relvars]
    minbucket = \"round(0.3 * min_split)\"

Fixed:
    [relvars]
    minbucket = \"round(0.3 * minsplit)\"
";
    RelvarCycle => "spotlang::relvar::cycle", Error,
"Relative variables are evaluated in dependency order, which a cycle makes impossible.

Wrong:
    rel a = b + 1
    rel b = a * 2

Fixed:
    rel a = x + 1
    rel b = a * 2
";
    BudgetDesignTooLarge => "spotlang::budget::design_too_large", Error,
"SPOT requires (design size + start points) × design replicates ≤ funEvals; otherwise the
initial design alone exceeds the budget.

Wrong:
    fun_evals = 20
    design = { size = 10, replicates = 3 }     # 30 evaluations

Fixed:
    fun_evals = 60
    design = { size = 10, replicates = 3 }
";
    BudgetNoSequential => "spotlang::budget::no_sequential", Warning,
"The initial design uses the whole budget, so the surrogate never proposes a point (SPOT
warns \"only building a design\").

Wrong:
    fun_evals = 10
    design = { size = 10 }

Fixed:
    fun_evals = 30
    design = { size = 10 }
";
    ControlReplicatesWithoutNoise => "spotlang::control::replicates_without_noise", Warning,
"`replicates` only applies to noisy objectives: with `noise = false` SPOT evaluates every new
point once.

Wrong:
    noise = false
    replicates = 5

Fixed:
    noise = true
    replicates = 5
";
    ModelEscapeWithoutEi => "spotlang::model::escape_without_ei", Warning,
"`escape` acts on the expected-improvement search: it sets a basin aside when the best EI
found is negligible, so with target `y` or `s` it never triggers.

Wrong:
    model = { type = \"kriging\", target = \"y\", escape = 0.001 }

Fixed:
    model = { type = \"kriging\", target = \"ei\", escape = 0.001 }
";
    ValidationNotFixed => "spotlang::validation::not_fixed", Error,
"Validation may override fixed variables (e.g. more episodes), but only ones the experiment
fixes; anything else would change the search space between tuning and validation.

Wrong:
    [validation]
    fixvars = { max_episode = 100 }

Fixed:
    [validation]
    fixvars = { max_episodes = 100 }
";
    ValidationNoDefault => "spotlang::validation::no_default", Error,
"The validation compares the tuned configuration with the default one, so every tuned variable
needs a default: its own `default`, or the objective's (test functions have none).

Wrong:
    tune x1 : numeric [-5, 10]
    validate { replicates = 10 }

Fixed:
    tune x1 : numeric [-5, 10] default 2.5
    validate { replicates = 10 }
";
    CommandMissing => "spotlang::command::missing", Error,
"`objective = \"command\"` runs an external program, which the spec must name.

Wrong:
    [experiment]
    objective = \"command\"

Fixed:
    [objective]
    command = [\"python3\", \"train.py\"]
    mode = \"worker\"
";
    CommandEmpty => "spotlang::command::empty", Error,
"The command array must hold at least the program.

Wrong:
    [objective]
    command = []

Fixed:
    [objective]
    command = [\"python3\", \"train.py\"]
";
    CommandUnexpected => "spotlang::command::unexpected", Error,
"A top-level `[objective]` table configures the `command` objective; other objectives do not
read it.

Wrong:
    [experiment]
    objective = \"branin\"
    [objective]
    command = [\"python3\", \"train.py\"]

Fixed:
    [experiment]
    objective = \"command\"
";
    CommandUnrunnable => "spotlang::command::unrunnable", Error,
"The program of a `command` objective must exist and be executable, and its working folder
must exist, before a run starts. Relative paths (`./train.sh`, `cwd = \"work\"`) are resolved
against the spec file's folder, whichever folder spotlang is started from; a bare name
(`python3`) is looked up on PATH. `spotlang check` looks at the file system for this; nothing
is started.

Wrong:
    [objective]
    command = [\"./trian.sh\"]

Fixed:
    [objective]
    command = [\"./train.sh\"]   # beside the spec, and `chmod +x train.sh`
";
    ExecutorUnusedSetting => "spotlang::executor::unused_setting", Warning,
"A Slurm setting of `control.executor` (partition, cpus_per_task, mem, time, srun_args) is
given while the executor is local, where nothing reads it. `spotlang run --executor slurm`
would use it; otherwise remove it.

Wrong:
    [control]
    executor = { partition = \"gpu\" }

Fixed:
    [control]
    executor = { type = \"slurm\", partition = \"gpu\" }
";
    ExecutorBadValue => "spotlang::executor::bad_value", Error,
"A Slurm setting of `control.executor` is not in Slurm's notation. `time` is minutes, or
MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS (as `srun --time` takes it); `mem` is a whole
number with an optional unit K, M, G or T (megabytes without one, as `srun --mem`).

Wrong:
    executor = { type = \"slurm\", time = \"2h\", mem = \"4 GB\" }

Fixed:
    executor = { type = \"slurm\", time = \"2:00:00\", mem = \"4G\" }
";
    LimitExceeded => "spotlang::limit::exceeded", Error,
"A size is beyond what spotlang can run on one machine: it would exhaust memory or the stack,
or turn numbers into infinities, long before the first result. The limits:

    tuned variables                               at most 1,000
    levels of one factor                          at most 10,000
    control.fun_evals, control.design.size        at most 20,000 (the Kriging model holds
                                                  an n x n matrix of the evaluations)
    control.replicates, control.batch,
    control.design.replicates,
    validation.replicates                         at most 10,000
    control.optimizer.population                  at most 100,000
    bounds (tuning scale)                         within [-1e150, 1e150], and finite in the
                                                  natural scale (after the transform)
    command timeout                               at most 1e9 seconds
    one expression                                at most 256 operators, and parentheses
                                                  and calls nested at most 32 deep

Wrong:
    [control]
    fun_evals = 1000000

Fixed:
    [control]
    fun_evals = 1000
";
    ValueControlCharacter => "spotlang::value::control_character", Error,
"A name or a string value (the experiment name, a factor level, a fixed string) holds a
control character: an escape sequence, a carriage return, a bidirectional override. Such
text would drive the terminal that shows a report, or hide what a spreadsheet cell says, so
it is refused.

Wrong:
    levels = [\"relu\\u001b[2J\", \"tanh\"]

Fixed:
    levels = [\"relu\", \"tanh\"]
";
    WarmUnreadable => "spotlang::warm::unreadable", Error,
"An entry of `control.warm_start` names no readable run: a run folder (with `journal.jsonl`)
or a journal file. Paths are relative to the spec's folder.

Wrong:
    [control]
    warm_start = [\"runs/brannin\"]

Fixed:
    [control]
    warm_start = [\"runs/branin\"]
";
    WarmObjective => "spotlang::warm::objective", Error,
"The earlier run measured another objective: its values mean something else, so they cannot
start this run.

Wrong:
    # runs/sphere was a run of objective = \"sphere\"
    [experiment]
    objective = \"branin\"
    [control]
    warm_start = [\"runs/sphere\"]

Fixed:
    [control]
    warm_start = [\"runs/branin\"]   # a run of the same objective
";
    WarmNoPlan => "spotlang::warm::no_plan", Warning,
"A warm-start journal has no `plan.json` beside it, so its objective and fixed variables
cannot be compared with this spec's; its parameters are mapped by name as they are.

Wrong:
    warm_start = [\"saved/journal.jsonl\"]   # copied without its plan.json

Fixed:
    warm_start = [\"runs/branin\"]           # the whole run folder
";
    WarmVariableGone => "spotlang::warm::variable_gone", Warning,
"The earlier run tuned a variable this spec neither tunes nor fixes (renamed or removed): its
values are ignored, so the old results are read as if it did not matter.

Wrong:
    # the old run tuned `lr`; this spec calls it `learning_rate`
    [tunevars.learning_rate]

Fixed:
    [tunevars.lr]     # keep the name, so old values map onto it
";
    WarmVariableFixed => "spotlang::warm::variable_fixed", Warning,
"The earlier run tuned a variable this spec fixes: only its evaluations at the fixed value are
used.

Wrong:
    [fixvars]
    x2 = 3.3       # tuned in the old run: few old points have exactly this value

Fixed:
    [tunevars.x2]  # tune it again, or accept the smaller warm start
";
    WarmVariableMissing => "spotlang::warm::variable_missing", Error,
"This spec tunes a variable the earlier run did not have, and it has no default: no old
evaluation says where it was, so none can be used. With a default, old evaluations are taken
at the default (a warning, `spotlang::warm::variable_default`).

Wrong:
    [tunevars.x3]
    type = \"numeric\"
    lower = 0
    upper = 1

Fixed:
    [tunevars.x3]
    type = \"numeric\"
    lower = 0
    upper = 1
    default = 0.5   # the value the old run used, if it had one
";
    WarmVariableDefault => "spotlang::warm::variable_default", Warning,
"This spec tunes a variable the earlier run did not have; its old evaluations are taken at the
variable's default. Right when the old run used that value (e.g. it was fixed there).

Wrong:
    [tunevars.x3]
    default = 0.5   # the old run had x3 fixed at 0.9

Fixed:
    [tunevars.x3]
    default = 0.9
";
    WarmOutsideBounds => "spotlang::warm::outside_bounds", Warning,
"Some evaluations of the earlier run have a value outside this spec's bounds (natural scale)
or off an integer variable's grid; they are left out of the warm start.

Wrong:
    [tunevars.x1]
    lower = 0       # the old run searched [-5, 10]
    upper = 10

Fixed:
    [tunevars.x1]
    lower = -5      # or accept that the old points below 0 are not used
    upper = 10
";
    WarmLevelRemoved => "spotlang::warm::level_removed", Warning,
"Some evaluations of the earlier run use a factor level this spec no longer has; they are left
out of the warm start.

Wrong:
    levels = [\"relu\", \"tanh\"]            # the old run also tried \"swish\"

Fixed:
    levels = [\"relu\", \"tanh\", \"swish\"]
";
    WarmFixedDiffers => "spotlang::warm::fixed_differs", Warning,
"A fixed variable has another value than in the earlier run (or is fixed on one side only):
the old results were measured under other conditions and may not carry over.

Wrong:
    [fixvars]
    max_episodes = 200   # 100 in the old run

Fixed:
    [fixvars]
    max_episodes = 100
";
    WarmNothingUsed => "spotlang::warm::nothing_used", Warning,
"No evaluation of a warm-start source fits this spec's space; it contributes nothing.

Wrong:
    warm_start = [\"runs/wide\"]   # every old point lies outside the new bounds

Fixed:
    warm_start = []                # or widen the bounds
";
    InternalBug => "spotlang::internal::bug", Error,
"spotlang reached a state it should not. Please report the spec that triggered it.

Wrong:
    (no user mistake leads here)

Fixed:
    (a bug report with the spec file)
";
}
