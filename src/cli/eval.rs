//! `spotlang eval OBJECTIVE k=v… [--seed S] [--verbose]`: one evaluation, by hand.
//!
//! Prints the value alone on stdout, so it composes with shell tools; `--verbose` adds the
//! parameters, the time and the objective's extra information (per-episode returns for
//! `ddpg_pendulum`) on stderr. Values are read by the objective's schema where it has one
//! (an integer parameter takes `64`, a factor takes a level name), otherwise by their look.

use super::{EXIT_ERRORS, EXIT_OK, EXIT_USAGE};
use crate::exec::{Task, evaluate_one};
use crate::objective::{self, Context, EvalError, ParamKind, Schema};
use crate::value::{Params, Value};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The built-in objective, e.g. `ddpg_pendulum` or `branin`.
    pub objective: String,
    /// Parameters as `name=value` (natural scale); missing ones take the objective's defaults.
    pub params: Vec<String>,
    /// The evaluation's seed (spotlang's `seed_fun` default).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print the parameters, the time and per-episode details on stderr.
    #[arg(long, short)]
    pub verbose: bool,
}

/// A value read by its look: integer, then number, then string.
fn by_look(text: &str) -> Value {
    if let Ok(i) = text.parse::<i64>() {
        Value::Int(i)
    } else if let Ok(x) = text.parse::<f64>() {
        Value::Num(x)
    } else {
        Value::Str(text.to_string())
    }
}

fn by_kind(name: &str, text: &str, kind: &ParamKind) -> Result<Value, String> {
    match kind {
        ParamKind::Integer(_) => match by_look(text) {
            Value::Int(i) => Ok(Value::Int(i)),
            Value::Num(x) if x.fract() == 0.0 && x.abs() < 9.0e15 => Ok(Value::Int(x as i64)),
            _ => Err(format!("`{name}` takes an integer, got `{text}`")),
        },
        ParamKind::Numeric(_) => text
            .parse::<f64>()
            .map(Value::Num)
            .map_err(|_| format!("`{name}` takes a number, got `{text}`")),
        ParamKind::Factor { levels } => {
            if levels.iter().any(|l| l == text) {
                Ok(Value::Str(text.to_string()))
            } else {
                Err(format!(
                    "`{name}` takes one of {}, got `{text}`",
                    levels.join(", ")
                ))
            }
        }
    }
}

/// Parses `name=value` arguments, against the schema where there is one.
pub fn parse_params(schema: Option<&Schema>, args: &[String]) -> Result<Params, String> {
    let mut params = Params::new();
    for arg in args {
        let Some((name, text)) = arg.split_once('=') else {
            return Err(format!("expected `name=value`, got `{arg}`"));
        };
        let name = name.trim();
        if name.is_empty() {
            return Err(format!("missing parameter name in `{arg}`"));
        }
        let text = text.trim();
        let value = match schema {
            None => by_look(text),
            Some(s) => match s.params.iter().find(|p| p.name == name) {
                Some(p) => by_kind(name, text, &p.kind)?,
                None if s.open => by_look(text),
                None if s.vector.as_ref().is_some_and(|v| {
                    name.strip_prefix(v.prefix.as_str())
                        .and_then(|i| i.parse::<usize>().ok())
                        .is_some_and(|i| i >= 1 && v.max.is_none_or(|m| i <= m))
                }) =>
                {
                    text.parse::<f64>()
                        .map(Value::Num)
                        .map_err(|_| format!("`{name}` takes a number, got `{text}`"))?
                }
                None => {
                    let mut known: Vec<String> = Vec::new();
                    if let Some(v) = &s.vector {
                        known.push(match v.max {
                            Some(m) if m == v.min => format!("{p}1 … {p}{m}", p = v.prefix),
                            Some(m) => format!("{p}1 … {p}k (k ≤ {m})", p = v.prefix),
                            None => format!("{p}1 … {p}k", p = v.prefix),
                        });
                    }
                    known.extend(s.params.iter().map(|p| p.name.clone()));
                    let known: Vec<&str> = known.iter().map(String::as_str).collect();
                    let hint = known
                        .iter()
                        .map(|k| (strsim::jaro_winkler(k, name), *k))
                        .filter(|(score, _)| *score > 0.8)
                        .max_by(|a, b| a.0.total_cmp(&b.0))
                        .map(|(_, k)| format!(" (did you mean `{k}`?)"))
                        .unwrap_or_default();
                    return Err(format!(
                        "`{}` has no parameter `{name}`{hint}; it takes {}",
                        s.name,
                        known.join(", ")
                    ));
                }
            },
        };
        if params.insert(name.to_string(), value).is_some() {
            return Err(format!("`{name}` is given twice"));
        }
    }
    Ok(params)
}

/// The per-episode returns (or any other extra information) for `--verbose`.
fn describe_info(info: &serde_json::Value) -> String {
    match info.get("episode_returns").and_then(|r| r.as_array()) {
        Some(returns) => returns
            .iter()
            .enumerate()
            .map(|(i, r)| format!("episode {:>4}: {r}\n", i + 1))
            .collect(),
        None => format!("info: {info}\n"),
    }
}

pub fn run(args: Args) -> ExitCode {
    let name = args.objective.as_str();
    let schema = objective::schema(name);
    let params = match parse_params(schema.as_ref(), &args.params) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("spotlang eval: {e}");
            return ExitCode::from(EXIT_USAGE);
        }
    };
    let ctx = Context {
        jobs: 1,
        ..Context::default()
    };
    let obj = match objective::build_by_name(name, &ctx) {
        Ok(o) => o,
        Err(e) => {
            eprintln!(
                "spotlang eval: {e}; built-in objectives: {}",
                objective::names().join(", ")
            );
            return ExitCode::from(EXIT_USAGE);
        }
    };
    if args.verbose {
        let shown: Vec<String> = params.iter().map(|(k, v)| format!("{k}={v}")).collect();
        eprintln!("{name}({}) seed {}", shown.join(", "), args.seed);
    }
    let task = Task {
        params,
        seed: args.seed,
    };
    let outcome = evaluate_one(obj.as_ref(), &task);
    match outcome.result {
        Ok(ev) => {
            if args.verbose {
                if let Some(info) = &ev.info {
                    eprint!("{}", describe_info(info));
                }
                eprintln!("{:.3} s", outcome.seconds);
            }
            println!("{}", ev.y);
            ExitCode::from(EXIT_OK)
        }
        Err(e) => {
            eprintln!("spotlang eval: {name}: {e}");
            let code = match e {
                EvalError::Invalid(_) => EXIT_USAGE,
                _ => EXIT_ERRORS,
            };
            ExitCode::from(code)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objective::{Domain, ParamSchema};

    fn schema() -> Schema {
        let param = |name: &str, kind| ParamSchema {
            name: name.into(),
            kind,
            default: None,
            required: false,
            description: String::new(),
        };
        Schema {
            name: "demo".into(),
            description: String::new(),
            params: vec![
                param("num_hidden", ParamKind::Integer(Domain::at_least(1.0))),
                param("gamma", ParamKind::Numeric(Domain::open_closed(0.0, 1.0))),
                param(
                    "activation",
                    ParamKind::Factor {
                        levels: vec!["relu".into(), "swish".into()],
                    },
                ),
            ],
            vector: None,
            open: false,
        }
    }

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(std::string::ToString::to_string).collect()
    }

    #[test]
    fn values_by_look_without_a_schema() {
        let p = parse_params(None, &strings(&["a=3", "b=-0.5", "c=swish", "d=1e-3"]))
            .expect("well formed");
        assert_eq!(p["a"], Value::Int(3));
        assert_eq!(p["b"], Value::Num(-0.5));
        assert_eq!(p["c"], Value::Str("swish".into()));
        assert_eq!(p["d"], Value::Num(0.001));
    }

    #[test]
    fn values_by_schema_kind() {
        let s = schema();
        let p = parse_params(
            Some(&s),
            &strings(&["num_hidden=64.0", "gamma=1", "activation=swish"]),
        )
        .expect("valid");
        assert_eq!(p["num_hidden"], Value::Int(64));
        assert_eq!(p["gamma"], Value::Num(1.0));
        assert_eq!(p["activation"], Value::Str("swish".into()));
        for bad in [
            "num_hidden=2.5",
            "gamma=x",
            "activation=tanh",
            "gama=0.9",
            "noeq",
        ] {
            assert!(parse_params(Some(&s), &strings(&[bad])).is_err(), "{bad}");
        }
        let e = parse_params(Some(&s), &strings(&["gama=0.9"])).expect_err("unknown");
        assert!(e.contains("did you mean `gamma`"), "{e}");
        assert!(parse_params(None, &strings(&["a=1", "a=2"])).is_err());
    }
}
