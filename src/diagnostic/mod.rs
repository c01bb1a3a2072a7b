//! Diagnostics: a [`Diag`] is plain data (code, message, labelled spans, help); the checker
//! builds them only through the constructors below, so all user-facing wording can be reviewed
//! in this file. The code list with each code's explanation is `codes.rs`; rendering through
//! miette's graphical handler is `render.rs`; "did you mean" is `suggest.rs`. Codes are
//! `spotlang::<area>::<snake_case>`, stable, and never reused; `spotlang explain CODE` prints
//! [`Code::explain`].

use crate::span::Span;

mod codes;
mod render;
mod suggest;

pub use codes::{Code, Level};
pub use render::{render, sanitize};
pub use suggest::closest;
use suggest::did_you_mean;

/// A labelled span.
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    pub span: Span,
    pub text: String,
}

/// One problem found in a spec.
#[derive(Debug, Clone, PartialEq)]
pub struct Diag {
    pub code: Code,
    pub message: String,
    /// The first label is the primary one.
    pub labels: Vec<Label>,
    pub help: Option<String>,
}

impl Diag {
    pub fn new(code: Code, message: impl Into<String>) -> Diag {
        Diag {
            code,
            message: message.into(),
            labels: Vec::new(),
            help: None,
        }
    }

    pub fn label(mut self, span: Span, text: impl Into<String>) -> Diag {
        self.labels.push(Label {
            span,
            text: text.into(),
        });
        self
    }

    pub fn help(mut self, help: impl Into<String>) -> Diag {
        self.help = Some(help.into());
        self
    }

    pub fn is_error(&self) -> bool {
        self.code.level() == Level::Error
    }

    fn sort_key(&self) -> usize {
        self.labels.first().map_or(0, |l| l.span.start)
    }
}

fn list(items: &[&str]) -> String {
    items
        .iter()
        .map(|s| format!("`{s}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn num(x: f64) -> String {
    crate::numfmt::fmt_num(x)
}

// ---- constructors: all wording lives below ------------------------------------------------

pub fn toml_syntax(span: Span, message: String) -> Diag {
    Diag::new(Code::SyntaxToml, format!("TOML syntax error: {message}"))
        .label(span, "here")
        .help("see docs/language.md for the TOML form of a spec")
}

pub fn spot_syntax(span: Span, message: String) -> Diag {
    Diag::new(Code::SyntaxSpot, format!(".spot syntax error: {message}"))
        .label(span, message)
        .help("see grammar/README.md for the .spot grammar")
}

pub fn expression_syntax(span: Span, message: String) -> Diag {
    Diag::new(Code::SyntaxExpression, format!("invalid expression: {message}"))
        .label(span, message)
        .help("expressions use numbers, names, + - * / ^, parentheses and functions such as round(…), max(…)")
}

pub fn unknown_function(name: &str, span: Span) -> Diag {
    let names: Vec<&str> = crate::expr::Func::ALL.iter().map(|f| f.name()).collect();
    Diag::new(Code::UnknownFunction, format!("unknown function `{name}`"))
        .label(span, "not a known function")
        .help(match did_you_mean(name, &names) {
            Some(h) => h,
            None => format!("known functions: {}", list(&names)),
        })
}

pub fn internal_bug(span: Span, what: &str) -> Diag {
    Diag::new(Code::InternalBug, format!("internal error: {what}"))
        .label(span, "while reading this")
        .help("this is a bug in spotlang; please report it with the spec that triggers it")
}

pub fn unknown_extension(path: &str) -> Diag {
    Diag::new(
        Code::FileUnknownExtension,
        format!("`{path}`: a spec file must end in `.toml` or `.spot`"),
    )
    .help("rename the file, e.g. `experiment.toml`")
}

pub fn unreadable(path: &str, err: &str) -> Diag {
    Diag::new(Code::FileUnreadable, format!("cannot read `{path}`: {err}"))
}

pub fn duplicate_key(key: &str, span: Span, first: Span) -> Diag {
    Diag::new(Code::KeyDuplicate, format!("`{key}` is given twice"))
        .label(span, "given again here")
        .label(first, "first given here")
        .help("keep one of the two")
}

pub fn unknown_key(key: &str, span: Span, context: &str, allowed: &[&str]) -> Diag {
    Diag::new(
        Code::KeyUnknown,
        format!("unknown key `{key}` in {context}"),
    )
    .label(span, "unknown key")
    .help(match did_you_mean(key, allowed) {
        Some(h) => h,
        None => format!("{context} accepts {}", list(allowed)),
    })
}

pub fn spot_r_name(key: &str, span: Span, snake: &str) -> Diag {
    Diag::new(
        Code::KeySpotRName,
        format!("`{key}` is SPOT's R name; spotlang spells it `{snake}`"),
    )
    .label(span, "R name")
    .help(format!("write `{snake}`"))
}

pub fn missing_key(key: &str, span: Span, context: &str, example: &str) -> Diag {
    Diag::new(Code::KeyMissing, format!("{context} needs `{key}`"))
        .label(span, format!("`{key}` is missing here"))
        .help(format!("add e.g. `{example}`"))
}

pub fn wrong_type(key: &str, span: Span, expected: &str, found: &str) -> Diag {
    Diag::new(
        Code::ValueWrongType,
        format!("`{key}` must be {expected}, found {found}"),
    )
    .label(span, format!("expected {expected}"))
}

pub fn unknown_choice(key: &str, span: Span, value: &str, known: &[&str]) -> Diag {
    Diag::new(
        Code::ValueUnknownChoice,
        format!("`{value}` is not a valid `{key}`"),
    )
    .label(span, "unknown value")
    .help(match did_you_mean(value, known) {
        Some(h) => format!("{h} (known: {})", list(known)),
        None => format!("known values: {}", list(known)),
    })
}

pub fn out_of_range(key: &str, span: Span, value: f64, range: &str) -> Diag {
    Diag::new(
        Code::ValueOutOfRange,
        format!("`{key}` = {} is outside {range}", num(value)),
    )
    .label(span, format!("must be in {range}"))
}

pub fn limit_exceeded(what: &str, value: f64, limit: &str, span: Span) -> Diag {
    Diag::new(
        Code::LimitExceeded,
        format!(
            "{what} = {} is beyond what spotlang can run ({limit})",
            num(value)
        ),
    )
    .label(span, format!("must be {limit}"))
    .help("`spotlang explain spotlang::limit::exceeded` lists every limit")
}

pub fn control_character(what: &str, text: &str, span: Span) -> Diag {
    Diag::new(
        Code::ValueControlCharacter,
        format!("{what} holds a control character: {}", sanitize(text)),
    )
    .label(span, "control characters are not allowed here")
    .help("remove the escape sequence or control character")
}

pub fn not_positive(key: &str, span: Span, value: f64) -> Diag {
    Diag::new(
        Code::ValueNotPositive,
        format!("`{key}` must be a positive count, got {}", num(value)),
    )
    .label(span, "must be at least 1")
}

pub fn not_integer(key: &str, span: Span, value: f64) -> Diag {
    Diag::new(
        Code::ValueNotInteger,
        format!(
            "`{key}` must be a whole number, but evaluates to {}",
            num(value)
        ),
    )
    .label(span, format!("evaluates to {}", num(value)))
    .help("round it, e.g. `round(2.5 * dim)`")
}

fn unknown_name_of(code: Code, what: &str, name: &str, span: Span, known: &[&str]) -> Diag {
    Diag::new(code, format!("unknown {what} `{name}`"))
        .label(span, format!("not a known {what}"))
        .help(match did_you_mean(name, known) {
            Some(h) => format!("{h} (known: {})", list(known)),
            None => format!("known {what}s: {}", list(known)),
        })
}

pub fn unknown_objective(name: &str, span: Span, known: &[&str]) -> Diag {
    unknown_name_of(Code::ObjectiveUnknown, "objective", name, span, known)
}

pub fn unknown_transform(name: &str, span: Span, known: &[&str]) -> Diag {
    unknown_name_of(Code::TransformUnknown, "transform", name, span, known)
}

pub fn unknown_design(name: &str, span: Span, known: &[&str]) -> Diag {
    unknown_name_of(Code::DesignUnknown, "design", name, span, known)
}

pub fn unknown_model(name: &str, span: Span, known: &[&str]) -> Diag {
    unknown_name_of(Code::ModelUnknown, "model", name, span, known)
}

pub fn unknown_optimizer(name: &str, span: Span, known: &[&str]) -> Diag {
    unknown_name_of(Code::OptimizerUnknown, "optimizer", name, span, known)
}

pub fn unknown_var_type(name: &str, span: Span) -> Diag {
    let known = ["integer", "numeric", "factor"];
    let alias = match name {
        "int" | "Integer" | "discrete" => Some("integer"),
        "float" | "double" | "real" | "continuous" | "Numeric" | "num" => Some("numeric"),
        "categorical" | "choice" | "Factor" | "category" => Some("factor"),
        _ => None,
    };
    Diag::new(
        Code::VarUnknownType,
        format!("unknown variable type `{name}`"),
    )
    .label(span, "not a variable type")
    .help(
        match alias
            .map(str::to_string)
            .or_else(|| closest(name, known).map(str::to_string))
        {
            Some(t) => format!("did you mean `{t}`? (types: `integer`, `numeric`, `factor`)"),
            None => "types: `integer`, `numeric`, `factor`".to_string(),
        },
    )
}

pub fn no_tuned_variables(span: Span) -> Diag {
    Diag::new(Code::VarNone, "the spec tunes no variables")
        .label(span, "in this experiment")
        .help("declare at least one `[tunevars.NAME]` (TOML) or `tune NAME : …` (.spot)")
}

pub fn invalid_name(name: &str, span: Span) -> Diag {
    let fixed: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let fixed = if fixed.starts_with(|c: char| c.is_ascii_digit()) || fixed.is_empty() {
        format!("_{fixed}")
    } else {
        fixed
    };
    Diag::new(
        Code::VarInvalidName,
        format!("`{name}` is not a valid variable name"),
    )
    .label(
        span,
        "letters, digits and `_` only, not starting with a digit",
    )
    .help(format!("rename it, e.g. `{fixed}`"))
}

pub fn declared_twice(name: &str, span: Span, first: Span, first_kind: &str, kind: &str) -> Diag {
    Diag::new(
        Code::VarDeclaredTwice,
        format!("`{name}` is declared as {first_kind} and as {kind}"),
    )
    .label(span, format!("{kind} here"))
    .label(first, format!("{first_kind} here"))
    .help("a variable is either tuned, fixed or relative; remove one declaration")
}

pub fn bounds_missing(name: &str, span: Span, which: &str) -> Diag {
    Diag::new(
        Code::BoundsMissing,
        format!(
            "`{name}` needs {} `{which}` bound",
            if which == "upper" { "an" } else { "a" }
        ),
    )
    .label(span, format!("no `{which}` given"))
    .help("integer and numeric variables need `lower` and `upper` (in the tuning scale)")
}

pub fn bounds_inverted(name: &str, lower: (f64, Span), upper: (f64, Span)) -> Diag {
    let help = if lower.0 == upper.0 {
        format!("a variable with one value is a fixed one: move `{name}` to fixvars")
    } else {
        "swap the two bounds".to_string()
    };
    Diag::new(
        Code::BoundsInverted,
        format!(
            "`{name}`: lower bound {} is not below upper bound {}",
            num(lower.0),
            num(upper.0)
        ),
    )
    .label(lower.1, "lower")
    .label(upper.1, "upper")
    .help(help)
}

pub fn bounds_fractional(name: &str, span: Span, value: f64) -> Diag {
    Diag::new(
        Code::BoundsFractionalInteger,
        format!(
            "`{name}` is an integer variable but has the fractional bound {}",
            num(value)
        ),
    )
    .label(span, "not a whole number")
    .help(format!(
        "use {} or {}, or declare `{name}` numeric",
        num(value.floor()),
        num(value.ceil())
    ))
}

pub fn bounds_outside_domain(
    name: &str,
    span: Span,
    transform: &str,
    natural: (f64, f64),
    domain: &str,
) -> Diag {
    Diag::new(
        Code::BoundsOutsideDomain,
        format!(
            "`{name}`: the bounds give natural values [{}, {}] through `{transform}`, outside the objective's domain {domain}",
            num(natural.0),
            num(natural.1)
        ),
    )
    .label(span, format!("natural scale [{}, {}]", num(natural.0), num(natural.1)))
    .help(format!(
        "bounds are in the tuning scale; choose them so that `{transform}` maps them into {domain}"
    ))
}

pub fn bounds_natural_scale(
    name: &str,
    span: Span,
    transform: &str,
    lower: f64,
    upper: f64,
) -> Diag {
    let inv = if transform.contains('2') {
        "log2"
    } else {
        "log10"
    };
    Diag::new(
        Code::BoundsNaturalScale,
        format!(
            "`{name}`: bounds [{}, {}] look like natural-scale values, but `{transform}` reads them as exponents",
            num(lower),
            num(upper)
        ),
    )
    .label(span, format!("searched as {transform} of these"))
    .help(format!(
        "write the bounds as exponents, e.g. lower = {inv}({}) = {}",
        num(lower),
        num(if inv == "log2" { lower.log2() } else { lower.log10() })
    ))
}

pub fn factor_no_levels(name: &str, span: Span) -> Diag {
    Diag::new(
        Code::FactorNoLevels,
        format!("factor `{name}` has no levels"),
    )
    .label(span, "needs `levels`")
    .help("list the levels, e.g. `levels = [\"relu\", \"swish\"]` or `{relu, swish}` in .spot")
}

pub fn factor_duplicate_level(name: &str, level: &str, span: Span, first: Span) -> Diag {
    Diag::new(
        Code::FactorDuplicateLevel,
        format!("factor `{name}` lists the level `{level}` twice"),
    )
    .label(span, "repeated here")
    .label(first, "first listed here")
    .help("each level must appear once; remove the repetition")
}

pub fn factor_unsupported_level(name: &str, level: &str, span: Span, known: &[&str]) -> Diag {
    Diag::new(
        Code::FactorUnsupportedLevel,
        format!("the objective does not support `{level}` for `{name}`"),
    )
    .label(span, "unsupported level")
    .help(match did_you_mean(level, known) {
        Some(h) => format!("{h} (supported: {})", list(known)),
        None => format!("supported levels: {}", list(known)),
    })
}

pub fn factor_ignored_key(name: &str, key: &str, span: Span) -> Diag {
    Diag::new(
        Code::FactorIgnoredKey,
        format!("`{key}` has no effect on the factor `{name}`"),
    )
    .label(span, "ignored")
    .help("a factor is coded 1..L by its levels; remove this key")
}

pub fn default_out_of_bounds(
    name: &str,
    span: Span,
    natural: &str,
    tuning: Option<f64>,
    bounds: (f64, f64),
    natural_bounds: (f64, f64),
) -> Diag {
    let tuning = match tuning {
        Some(t) => format!("tuning scale {}", num(t)),
        None => "no tuning-scale value reaches it".to_string(),
    };
    Diag::new(
        Code::DefaultOutOfBounds,
        format!(
            "default of `{name}` ({natural}; {tuning}) lies outside the bounds [{}, {}] (natural scale [{}, {}])",
            num(bounds.0),
            num(bounds.1),
            num(natural_bounds.0),
            num(natural_bounds.1)
        ),
    )
    .label(span, "outside the bounds")
    .help("defaults are written in the natural scale; widen the bounds or change the default")
}

pub fn default_not_a_level(name: &str, value: &str, span: Span, levels: &[&str]) -> Diag {
    Diag::new(
        Code::DefaultNotALevel,
        format!("default `{value}` of `{name}` is not one of its levels"),
    )
    .label(span, "not a level")
    .help(match did_you_mean(value, levels) {
        Some(h) => format!("{h} (levels: {})", list(levels)),
        None => format!("levels: {}", list(levels)),
    })
}

pub fn default_off_grid(name: &str, span: Span, natural: f64, tuning: f64) -> Diag {
    Diag::new(
        Code::DefaultOffGrid,
        format!(
            "default {} of the integer variable `{name}` is not on its grid (tuning scale {})",
            num(natural),
            num(tuning)
        ),
    )
    .label(span, "not reachable by a whole tuning value")
    .help("integer variables take whole numbers in the tuning scale; pick a default they can reach")
}

pub fn default_schema_outside(name: &str, span: Span, natural: &str) -> Diag {
    Diag::new(
        Code::DefaultSchemaOutside,
        format!(
            "the objective's default {natural} for `{name}` lies outside the declared bounds, so the plan has no default for it"
        ),
    )
    .label(span, "declared here")
    .help("give `default` explicitly, or widen the bounds to include the objective's default")
}

pub fn design_defaults_incomplete(span: Span, missing: &[&str]) -> Diag {
    Diag::new(
        Code::DesignDefaultsIncomplete,
        format!(
            "`include_defaults` needs a default for every tuned variable; missing: {}",
            list(missing)
        ),
    )
    .label(span, "asks for the default configuration")
    .help("give those variables a `default`, or set `include_defaults = false`")
}

pub fn unknown_param(name: &str, span: Span, objective: &str, known: &[&str]) -> Diag {
    Diag::new(
        Code::ObjectiveUnknownParam,
        format!("objective `{objective}` has no parameter `{name}`"),
    )
    .label(span, "not accepted by the objective")
    .help(match did_you_mean(name, known) {
        Some(h) => h,
        None if known.is_empty() => "this objective takes no named parameters".to_string(),
        None => format!("`{objective}` accepts {}", list(known)),
    })
}

pub fn missing_param(names: &[String], span: Span, objective: &str) -> Diag {
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    Diag::new(
        Code::ObjectiveMissingParam,
        format!("objective `{objective}` needs {}", list(&names)),
    )
    .label(span, "this objective")
    .help("tune or fix every required parameter")
}

pub fn kind_mismatch(name: &str, span: Span, declared: &str, expected: &str) -> Diag {
    Diag::new(
        Code::ObjectiveKindMismatch,
        format!("`{name}` is declared {declared}, but the objective takes {expected}"),
    )
    .label(span, format!("declared {declared}"))
    .help(format!("declare `{name}` as {expected}"))
}

pub fn fixed_outside_domain(name: &str, span: Span, value: &str, domain: &str) -> Diag {
    Diag::new(
        Code::ObjectiveFixedOutsideDomain,
        format!("`{name}` = {value} is not a value the objective accepts ({domain})"),
    )
    .label(span, format!("must be {domain}"))
}

pub fn unknown_name(name: &str, span: Span, known: &[&str], context: &str) -> Diag {
    Diag::new(
        Code::ExprUnknownName,
        format!("unknown name `{name}` in {context}"),
    )
    .label(span, "not defined")
    .help(match did_you_mean(name, known) {
        Some(h) => h,
        None if known.is_empty() => format!("{context} cannot use names"),
        None => format!("{context} can use {}", list(known)),
    })
}

pub fn relvar_cycle(cycle: &[String], span: Span, others: Vec<(Span, String)>) -> Diag {
    let mut d = Diag::new(
        Code::RelvarCycle,
        format!(
            "relative variables depend on each other in a cycle: {}",
            cycle.join(" → ")
        ),
    )
    .label(span, "this one starts the cycle");
    for (s, n) in others {
        d = d.label(s, format!("`{n}` is part of it"));
    }
    d.help("a relative variable may only use tuned, fixed and earlier relative variables without going round")
}

pub fn design_too_large(
    span: Span,
    initial: usize,
    configs: usize,
    reps: usize,
    fun_evals: usize,
) -> Diag {
    Diag::new(
        Code::BudgetDesignTooLarge,
        format!(
            "the initial design needs {initial} evaluations ({configs} configurations × {reps} replicates), more than fun_evals = {fun_evals}"
        ),
    )
    .label(span, format!("budget {fun_evals}"))
    .help(format!(
        "raise `fun_evals` to at least {initial}, or shrink the design's size or replicates"
    ))
}

pub fn no_sequential(span: Span, fun_evals: usize) -> Diag {
    Diag::new(
        Code::BudgetNoSequential,
        format!("the initial design uses all {fun_evals} evaluations; no sequential step will run"),
    )
    .label(span, "fully spent by the design")
    .help("SPOT warns \"only building a design\" here; raise `fun_evals` to let the model propose points")
}

pub fn replicates_without_noise(span: Span, reps: usize) -> Diag {
    Diag::new(
        Code::ControlReplicatesWithoutNoise,
        format!("`replicates = {reps}` has no effect with `noise = false`"),
    )
    .label(span, "ignored")
    .help("SPOT evaluates new points once when noise is off; set `noise = true` or remove `replicates`")
}

pub fn escape_without_ei(span: Span, target: &str) -> Diag {
    Diag::new(
        Code::ModelEscapeWithoutEi,
        format!("`escape` has no effect with target `{target}`"),
    )
    .label(span, "ignored")
    .help("basins are only set aside by the EI search; set `target = \"ei\"` or remove `escape`")
}

pub fn validation_not_fixed(name: &str, span: Span) -> Diag {
    Diag::new(
        Code::ValidationNotFixed,
        format!("validation overrides `{name}`, which is not a fixed variable"),
    )
    .label(span, "not in fixvars")
    .help(format!(
        "validation may only change fixed variables; add `{name}` to the experiment's fixvars"
    ))
}

pub fn validation_no_default(span: Span, missing: &[&str]) -> Diag {
    Diag::new(
        Code::ValidationNoDefault,
        format!(
            "the validation compares against the default configuration, but {} {} no default",
            list(missing),
            if missing.len() == 1 { "has" } else { "have" }
        ),
    )
    .label(span, "needs a default for every tuned variable")
    .help("give each tuned variable a `default` (natural scale), or drop the validation block")
}

pub fn command_missing(span: Span) -> Diag {
    Diag::new(
        Code::CommandMissing,
        "objective `command` needs a program to run",
    )
    .label(span, "no program given")
    .help("TOML: add `[objective]` with `command = [\"python3\", \"train.py\"]`; .spot: `objective command { run = [\"python3\", \"train.py\"] }`")
}

pub fn command_empty(span: Span) -> Diag {
    Diag::new(Code::CommandEmpty, "the command is empty")
        .label(span, "needs at least the program")
        .help("give the program and its arguments, e.g. `[\"python3\", \"train.py\"]`")
}

pub fn command_unrunnable(span: Span, what: &str, reason: &str) -> Diag {
    Diag::new(Code::CommandUnrunnable, format!("the command cannot start: {reason}"))
        .label(span, format!("this {what}"))
        .help("relative paths are resolved against the spec file's folder; fix the path, or `chmod +x` the program")
}

pub fn command_unexpected(span: Span, objective: &str) -> Diag {
    Diag::new(
        Code::CommandUnexpected,
        format!(
            "an objective table is only used with `objective = \"command\"`, not `{objective}`"
        ),
    )
    .label(span, "ignored by this objective")
    .help("remove the table, or set the experiment's objective to `command`")
}

pub fn executor_setting_unused(key: &str, span: Span) -> Diag {
    Diag::new(
        Code::ExecutorUnusedSetting,
        format!("`{key}` is a Slurm setting, but the executor is local"),
    )
    .label(span, "not used by the local executor")
    .help("add `type = \"slurm\"` to the executor, run with `--executor slurm`, or remove it")
}

pub fn executor_bad_value(key: &str, span: Span, value: &str, expected: &str) -> Diag {
    Diag::new(
        Code::ExecutorBadValue,
        format!("`{key}` = {value:?} is not in Slurm's notation"),
    )
    .label(span, format!("expected {expected}"))
    .help(format!("write it as {expected}"))
}

// ---- control.warm_start (checked against the files by `spotlang check` and `run`)

pub fn warm_unreadable(span: Span, source: &str, why: &str) -> Diag {
    Diag::new(
        Code::WarmUnreadable,
        format!(
            "warm start `{}` cannot be read: {}",
            sanitize(source),
            sanitize(why)
        ),
    )
    .label(span, "no run here")
    .help("name a spotlang run folder or its journal.jsonl, relative to the spec's folder")
}

pub fn warm_objective(span: Span, source: &str, old: &str, new: &str) -> Diag {
    Diag::new(
        Code::WarmObjective,
        format!(
            "warm start `{}` is a run of objective `{}`, this spec tunes `{}`",
            sanitize(source),
            sanitize(old),
            sanitize(new)
        ),
    )
    .label(span, "another objective")
    .help("warm-start only from runs of the same objective; remove this entry")
}

pub fn warm_no_plan(span: Span, source: &str) -> Diag {
    Diag::new(
        Code::WarmNoPlan,
        format!(
            "warm start `{}` has no plan.json beside its journal: objective and fixed variables are not compared",
            sanitize(source)
        ),
    )
    .label(span, "journal without its plan")
    .help("name the whole run folder to have them compared")
}

pub fn warm_variable_gone(span: Span, source: &str, name: &str, new_names: &[&str]) -> Diag {
    let hint = did_you_mean(name, new_names).map_or(String::new(), |h| format!("; {h}"));
    Diag::new(
        Code::WarmVariableGone,
        format!(
            "`{}` was tuned in warm start `{}` but is not in this spec's space; its values are ignored",
            sanitize(name),
            sanitize(source)
        ),
    )
    .label(span, format!("tunes `{}`", sanitize(name)))
    .help(format!(
        "keep the variable's name to map its old values{hint}"
    ))
}

pub fn warm_variable_fixed(
    span: Span,
    source: &str,
    name: &str,
    value: &str,
    dropped: usize,
) -> Diag {
    Diag::new(
        Code::WarmVariableFixed,
        format!(
            "`{}` was tuned in warm start `{}` and is fixed at {} now: {dropped} old evaluations at other values are left out",
            sanitize(name),
            sanitize(source),
            sanitize(value)
        ),
    )
    .label(span, format!("tunes `{}`", sanitize(name)))
    .help("tune the variable again to use all old evaluations")
}

pub fn warm_variable_missing(span: Span, source: &str, name: &str) -> Diag {
    Diag::new(
        Code::WarmVariableMissing,
        format!(
            "warm start `{}` has no value of the tuned variable `{}`, and `{}` has no default: no old evaluation can be placed",
            sanitize(source),
            sanitize(name),
            sanitize(name)
        ),
    )
    .label(span, format!("lacks `{}`", sanitize(name)))
    .help(format!(
        "give `{}` the default the old run used, or warm-start from a run that tuned it (a renamed variable keeps its old name)",
        sanitize(name)
    ))
}

pub fn warm_variable_default(span: Span, source: &str, name: &str, default: &str) -> Diag {
    Diag::new(
        Code::WarmVariableDefault,
        format!(
            "warm start `{}` has no value of `{}`: its evaluations are taken at the default {}",
            sanitize(source),
            sanitize(name),
            sanitize(default)
        ),
    )
    .label(span, format!("lacks `{}`", sanitize(name)))
    .help("right if the old run used that value; otherwise change the default or drop the entry")
}

pub fn warm_outside_bounds(
    span: Span,
    source: &str,
    name: &str,
    bounds: (&str, &str),
    dropped: usize,
) -> Diag {
    Diag::new(
        Code::WarmOutsideBounds,
        format!(
            "{dropped} evaluations of warm start `{}` have `{}` outside [{}, {}] (natural scale) or off its grid; they are left out",
            sanitize(source),
            sanitize(name),
            sanitize(bounds.0),
            sanitize(bounds.1)
        ),
    )
    .label(span, format!("{dropped} left out"))
    .help(format!(
        "widen the bounds of `{}` to use them",
        sanitize(name)
    ))
}

pub fn warm_level_removed(
    span: Span,
    source: &str,
    name: &str,
    level: &str,
    dropped: usize,
) -> Diag {
    Diag::new(
        Code::WarmLevelRemoved,
        format!(
            "{dropped} evaluations of warm start `{}` use the level `{}` of `{}`, which this spec does not have; they are left out",
            sanitize(source),
            sanitize(level),
            sanitize(name)
        ),
    )
    .label(span, format!("{dropped} left out"))
    .help(format!(
        "add the level `{}` back to use them",
        sanitize(level)
    ))
}

pub fn warm_fixed_differs(span: Span, source: &str, name: &str, old: &str, new: &str) -> Diag {
    Diag::new(
        Code::WarmFixedDiffers,
        format!(
            "fixed variable `{}` is {} in warm start `{}` and {} here: the old results were measured under other conditions",
            sanitize(name),
            sanitize(old),
            sanitize(source),
            sanitize(new)
        ),
    )
    .label(span, "other conditions")
    .help("fix it as the old run did, or accept that the warm start may mislead the model")
}

pub fn warm_nothing_used(span: Span, source: &str, total: usize) -> Diag {
    Diag::new(
        Code::WarmNothingUsed,
        format!(
            "none of the {total} evaluations of warm start `{}` fits this spec's space",
            sanitize(source)
        ),
    )
    .label(span, "contributes nothing")
    .help("remove the entry, or widen the space (the other warm-start diagnostics say why)")
}
