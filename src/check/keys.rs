//! The keys each table accepts, and SPOT's R names, which are recognised only to point at the
//! spotlang key.

pub const TOP: &[&str] = &[
    "experiment",
    "objective",
    "tunevars",
    "fixvars",
    "relvars",
    "control",
    "validation",
];
pub const EXPERIMENT: &[&str] = &["name", "objective"];
pub const TUNEVAR: &[&str] = &["type", "lower", "upper", "transform", "levels", "default"];
pub const CONTROL: &[&str] = &[
    "fun_evals",
    "noise",
    "replicates",
    "seed_spot",
    "seed_fun",
    "max_time",
    "plots",
    "stop_after_failures",
    "warm_start",
    "jobs",
    "batch",
    "design",
    "model",
    "optimizer",
    "imputation",
    "profile",
    "executor",
];
pub const DESIGN: &[&str] = &["type", "size", "replicates", "retries", "include_defaults"];
pub const MODEL: &[&str] = &[
    "type",
    "target",
    "use_lambda",
    "reinterpolate",
    "theta_lower",
    "theta_upper",
    "lambda_lower",
    "lambda_upper",
    "budget_per_parameter",
    "exploit_last",
    "exploit_jitter",
    "escape",
    "group_replicates",
    "warm_fit",
    "compress_tail",
];
pub const OPTIMIZER: &[&str] = &[
    "type",
    "fun_evals",
    "population",
    "f",
    "cr",
    "restarts",
    "polish",
    "multistart",
];
pub const IMPUTATION: &[&str] = &["method", "penalty"];
pub const EXECUTOR: &[&str] = &[
    "type",
    "workers",
    "retries",
    "partition",
    "cpus_per_task",
    "mem",
    "time",
    "srun_args",
];
pub const VALIDATION: &[&str] = &["replicates", "fixvars", "severity"];
pub const SEVERITY: &[&str] = &["alpha", "beta", "delta"];
pub const COMMAND: &[&str] = &["command", "mode", "timeout", "env", "cwd"];

/// SPOT's (R) spellings of spotlang keys.
const R_NAMES: &[(&str, &str)] = &[
    ("funEvals", "fun_evals"),
    ("seedSPOT", "seed_spot"),
    ("seedFun", "seed_fun"),
    ("maxTime", "max_time"),
    ("designControl", "design"),
    ("modelControl", "model"),
    ("optimizerControl", "optimizer"),
    ("yImputation", "imputation"),
    ("useLambda", "use_lambda"),
    ("thetaLower", "theta_lower"),
    ("thetaUpper", "theta_upper"),
    ("lambdaLower", "lambda_lower"),
    ("lambdaUpper", "lambda_upper"),
    ("budgetAlgTheta", "budget_per_parameter"),
    ("populationSize", "population"),
    ("F", "f"),
    ("CR", "cr"),
    ("multiStart", "restarts"),
    ("penaltyImputation", "penalty"),
    ("handleNAsMethod", "method"),
    ("transformFun", "transform"),
    ("types", "type"),
];

/// The spotlang key an R-style name stands for, if that key is allowed here.
pub fn r_name<'a>(key: &str, allowed: &[&'a str]) -> Option<&'a str> {
    if let Some((_, snake)) = R_NAMES.iter().find(|(r, _)| *r == key) {
        return allowed.iter().copied().find(|a| a == snake);
    }
    // Any other camelCase spelling of an allowed key (`includeDefaults`).
    if !key.chars().any(|c| c.is_ascii_uppercase()) {
        return None;
    }
    let mut snake = String::new();
    for c in key.chars() {
        if c.is_ascii_uppercase() {
            snake.push('_');
            snake.push(c.to_ascii_lowercase());
        } else {
            snake.push(c);
        }
    }
    allowed.iter().copied().find(|a| *a == snake)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn r_names_map_to_snake_case() {
        assert_eq!(r_name("funEvals", CONTROL), Some("fun_evals"));
        assert_eq!(r_name("designControl", CONTROL), Some("design"));
        assert_eq!(r_name("useLambda", MODEL), Some("use_lambda"));
        assert_eq!(r_name("includeDefaults", DESIGN), Some("include_defaults"));
        assert_eq!(r_name("useLambda", CONTROL), None);
        assert_eq!(r_name("fun_evls", CONTROL), None);
    }
}
