//! `spotlang schema`: a JSON Schema (draft 2020-12) of the TOML form, so editors (e.g. VS
//! Code's TOML extensions, with `#:schema` or a settings association) complete and validate
//! specs. It covers shape and enumerations; `spotlang check` covers the semantics.

use serde_json::{Value, json};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {}

fn count() -> Value {
    json!({
        "description": "a positive integer, or an expression over `dim` such as \"5 * dim\"",
        "anyOf": [ { "type": "integer", "minimum": 1 }, { "type": "string" } ]
    })
}

/// A count where 0 means "off" (`polish`, `exploit_last`).
fn count_or_zero() -> Value {
    json!({
        "description": "0 (off), a positive integer, or an expression over `dim` such as \"100 * dim\"",
        "anyOf": [ { "type": "integer", "minimum": 0 }, { "type": "string" } ]
    })
}

fn number() -> Value {
    json!({ "anyOf": [ { "type": "number" }, { "type": "string" } ] })
}

fn object(props: Value, required: &[&str]) -> Value {
    json!({ "type": "object", "additionalProperties": false, "properties": props, "required": required })
}

/// The schema as a JSON value.
pub fn json_schema() -> Value {
    let transforms: Vec<&str> = crate::transform::Transform::all_names().collect();
    let value = json!({ "type": ["string", "number", "integer"] });
    let warm_start = json!({ "type": "array", "items": { "type": "string", "minLength": 1 }, "description": "earlier run folders or journals to start from, relative to the spec's folder" });
    let fraction = json!({ "anyOf": [
        { "type": "number", "minimum": 0, "exclusiveMaximum": 1 }, { "type": "string" }
    ] });
    let executor = json!({ "anyOf": [ { "enum": ["local", "slurm"] }, object(json!({
                    "type": { "enum": ["local", "slurm"] },
                    "workers": count(),
                    "retries": count_or_zero(),
                    "partition": { "type": "string", "minLength": 1 },
                    "cpus_per_task": count(),
                    "mem": { "type": "string", "pattern": "^[0-9]+[KMGTkmgt]?$", "description": "per worker, as srun --mem" },
                    "time": { "type": "string", "description": "per worker, as srun --time: minutes or [D-]HH:MM:SS" },
                    "srun_args": { "type": "array", "items": { "type": "string" } }
                }), &[]) ] });
    let model = json!({ "anyOf": [ { "enum": ["kriging", "gp"] }, object(json!({
                    "type": { "enum": ["kriging", "gp"] },
                    "target": { "enum": ["y", "s", "ei"] },
                    "use_lambda": { "type": "boolean" },
                    "reinterpolate": { "type": "boolean" },
                    "theta_lower": number(), "theta_upper": number(),
                    "lambda_lower": number(), "lambda_upper": number(),
                    "budget_per_parameter": count(),
                    "exploit_last": count_or_zero(),
                    "exploit_jitter": { "type": "number", "minimum": 0, "maximum": 0.01 },
                    "escape": fraction,
                    "group_replicates": { "type": "boolean" },
                    "warm_fit": { "type": "number", "minimum": 0, "maximum": 100 },
                    "compress_tail": { "type": "boolean" }
                }), &[]) ] });
    let mut schema = json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://spotlang.invalid/spec.schema.json",
        "title": "spotlang experiment spec (TOML form)",
        "type": "object",
        "additionalProperties": false,
        "required": ["experiment", "tunevars"],
        "properties": {
            "experiment": object(json!({
                "name": { "type": "string" },
                "objective": { "type": "string", "enum": crate::objective::names() }
            }), &["name", "objective"]),
            "objective": object(json!({
                "command": { "type": "array", "items": { "type": "string" }, "minItems": 1 },
                "mode": { "enum": ["worker", "per-eval"] },
                "timeout": { "type": "number", "exclusiveMinimum": 0 },
                "env": { "type": "object", "additionalProperties": { "type": "string" } },
                "cwd": { "type": "string" }
            }), &["command"]),
            "tunevars": {
                "type": "object",
                "minProperties": 1,
                "additionalProperties": object(json!({
                    "type": { "enum": ["integer", "numeric", "factor"] },
                    "lower": { "type": "number", "description": "tuning scale" },
                    "upper": { "type": "number", "description": "tuning scale" },
                    "transform": { "enum": transforms },
                    "levels": { "type": "array", "items": value, "minItems": 1, "uniqueItems": true },
                    "default": { "description": "natural scale", "type": ["string", "number", "integer"] }
                }), &["type"])
            },
            "fixvars": { "type": "object", "additionalProperties": value },
            "relvars": { "type": "object", "additionalProperties": { "type": "string", "description": "expression, e.g. \"round(max(0.3 * minsplit, 1))\"" } },
            "control": object(json!({
                "fun_evals": count(),
                "noise": { "type": "boolean" },
                "replicates": count(),
                "seed_spot": { "type": "integer", "minimum": 0 },
                "seed_fun": { "type": "integer", "minimum": 0 },
                "max_time": number(),
                "plots": { "type": "boolean" },
                "jobs": count(),
                "batch": count(),
                "stop_after_failures": count_or_zero(),
                "design": { "anyOf": [ { "enum": ["lhd", "uniform"] }, object(json!({
                    "type": { "enum": ["lhd", "uniform"] },
                    "size": count(), "replicates": count(), "retries": count(),
                    "include_defaults": { "type": "boolean" }
                }), &[]) ] },
                "model": model,
                "optimizer": { "anyOf": [ { "enum": ["lhd", "de"] }, object(json!({
                    "type": { "enum": ["lhd", "de"] },
                    "fun_evals": count(), "population": count(),
                    "f": number(), "cr": number(), "restarts": count(),
                    "polish": count_or_zero(),
                    "multistart": count_or_zero()
                }), &[]) ] },
                "imputation": object(json!({
                    "method": { "enum": ["max", "mean"] },
                    "penalty": number()
                }), &[]),
                "profile": {
                    "enum": ["spot", "default"],
                    "description": "where the controls a spec does not set come from: spot (R SPOT's defaults) or default (spotlang's measured-best tuner, also when absent)"
                },
                "executor": executor
            }), &[]),
            "validation": object(json!({
                "replicates": count(),
                "fixvars": { "type": "object", "additionalProperties": value },
                "severity": object(json!({ "alpha": number(), "beta": number(), "delta": number() }), &[])
            }), &[])
        }
    });
    // Added after the fact: one more key in the literal above overflows json!'s recursion.
    if let Some(props) = schema
        .pointer_mut("/properties/control/properties")
        .and_then(Value::as_object_mut)
    {
        props.insert("warm_start".into(), warm_start);
    }
    schema
}

pub fn run(_args: Args) -> ExitCode {
    match serde_json::to_string_pretty(&json_schema()) {
        Ok(s) => {
            println!("{s}");
            ExitCode::from(super::EXIT_OK)
        }
        Err(e) => {
            eprintln!("cannot serialize the schema: {e}");
            ExitCode::from(super::EXIT_ERRORS)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::keys;

    fn props<'a>(v: &'a Value, path: &[&str]) -> Vec<&'a str> {
        let mut at = v;
        for p in path {
            at = &at[*p];
        }
        let mut names: Vec<&str> = at["properties"]
            .as_object()
            .map(|o| o.keys().map(String::as_str).collect())
            .unwrap_or_default();
        names.sort_unstable();
        names
    }

    fn sorted<'a>(keys: &[&'a str]) -> Vec<&'a str> {
        let mut k = keys.to_vec();
        k.sort_unstable();
        k
    }

    /// The schema and the checker must not drift apart: same keys in every table.
    #[test]
    fn schema_keys_match_the_checker() {
        let s = json_schema();
        assert_eq!(props(&s, &[]), sorted(keys::TOP));
        assert_eq!(
            props(&s, &["properties", "experiment"]),
            sorted(keys::EXPERIMENT)
        );
        assert_eq!(
            props(&s, &["properties", "objective"]),
            sorted(keys::COMMAND)
        );
        assert_eq!(
            props(&s, &["properties", "tunevars", "additionalProperties"]),
            sorted(keys::TUNEVAR)
        );
        let control = &s["properties"]["control"];
        assert_eq!(props(control, &[]), sorted(keys::CONTROL));
        let sub = |k: &str| props(&control["properties"][k]["anyOf"][1], &[]);
        assert_eq!(sub("design"), sorted(keys::DESIGN));
        assert_eq!(sub("model"), sorted(keys::MODEL));
        assert_eq!(sub("optimizer"), sorted(keys::OPTIMIZER));
        assert_eq!(sub("executor"), sorted(keys::EXECUTOR));
        assert_eq!(
            props(control, &["properties", "imputation"]),
            sorted(keys::IMPUTATION)
        );
        let v = &s["properties"]["validation"];
        assert_eq!(props(v, &[]), sorted(keys::VALIDATION));
        assert_eq!(
            props(v, &["properties", "severity"]),
            sorted(keys::SEVERITY)
        );
    }
}
