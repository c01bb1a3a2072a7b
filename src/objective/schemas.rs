//! What each built-in objective accepts: names, kinds, natural domains, defaults, levels.
//!
//! Kept apart from the implementations so the checker never needs to construct an objective,
//! and so everything `spotlang check` believes about an objective is reviewable in one file.

use super::{Domain, ParamKind, ParamSchema, Schema, VectorParams};
use crate::value::Value;

/// The schema of a built-in objective by name.
pub fn schema(name: &str) -> Option<Schema> {
    let (base, noisy) = match name.strip_suffix("_noisy") {
        Some(b) => (b, true),
        None => (name, false),
    };
    let vector = |min: usize, max: Option<usize>, domain: Domain| VectorParams {
        prefix: "x".into(),
        min,
        max,
        domain,
    };
    let (description, vec) = match base {
        "sphere" => (
            "Σ x_i²; minimum 0 at the origin",
            vector(1, None, Domain::REAL),
        ),
        "branin" => (
            "Branin-Hoo on x1 ∈ [-5, 10], x2 ∈ [0, 15]; minimum 0.397887",
            vector(2, Some(2), Domain::REAL),
        ),
        "rosenbrock" => (
            "Σ 100 (x_{i+1} − x_i²)² + (1 − x_i)²; minimum 0 at (1, …, 1)",
            vector(2, None, Domain::REAL),
        ),
        "hartmann6" => (
            "Hartmann-6 on [0, 1]^6; minimum −3.32237",
            vector(6, Some(6), Domain::closed(0.0, 1.0)),
        ),
        "ddpg_pendulum" if !noisy => return Some(ddpg_pendulum()),
        "command" if !noisy => return Some(command()),
        _ => return None,
    };
    let mut params = Vec::new();
    if noisy {
        params.push(ParamSchema {
            name: "noise_sd".into(),
            kind: ParamKind::Numeric(Domain::at_least(0.0)),
            default: Some(Value::Num(1.0)),
            required: false,
            description: "standard deviation of the additive Gaussian noise".into(),
        });
    }
    Some(Schema {
        name: name.to_string(),
        description: if noisy {
            format!("{description}, plus N(0, noise_sd²) noise drawn from the seed")
        } else {
            description.to_string()
        },
        params,
        vector: Some(vec),
        open: false,
    })
}

fn ddpg_pendulum() -> Schema {
    let p = |name: &str, kind: ParamKind, default: Value, description: &str| ParamSchema {
        name: name.into(),
        kind,
        default: Some(default),
        required: false,
        description: description.into(),
    };
    Schema {
        name: "ddpg_pendulum".into(),
        description: "DDPG (Keras tutorial agent) on Pendulum-v1; minimizes the negated average return of the last 40 episodes".into(),
        params: vec![
            p(
                "num_hidden",
                ParamKind::Integer(Domain::at_least(1.0)),
                Value::Int(256),
                "units in each hidden layer of actor and critic",
            ),
            p(
                "actor_lr",
                ParamKind::Numeric(Domain::positive()),
                Value::Num(0.001),
                "actor learning rate (Adam)",
            ),
            p(
                "critic_lr",
                ParamKind::Numeric(Domain::positive()),
                Value::Num(0.002),
                "critic learning rate (Adam)",
            ),
            p(
                "gamma",
                ParamKind::Numeric(Domain::open_closed(0.0, 1.0)),
                Value::Num(0.99),
                "discount factor",
            ),
            p(
                "tau",
                ParamKind::Numeric(Domain::open_closed(0.0, 1.0)),
                Value::Num(0.005),
                "target-network update rate",
            ),
            p(
                "activation",
                ParamKind::Factor {
                    levels: vec!["relu".into(), "swish".into(), "sigmoid".into()],
                },
                Value::Str("relu".into()),
                "hidden-layer activation",
            ),
            p(
                "max_episodes",
                ParamKind::Integer(Domain::at_least(1.0)),
                Value::Int(100),
                "training episodes",
            ),
        ],
        vector: None,
        open: false,
    }
}

fn command() -> Schema {
    Schema {
        name: "command".into(),
        description: "an external program, spoken to through a JSON-lines protocol; it receives every declared variable".into(),
        params: Vec::new(),
        vector: None,
        open: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_has_a_schema() {
        for name in crate::objective::names() {
            let s = schema(name).unwrap_or_else(|| panic!("no schema for {name}"));
            assert_eq!(s.name, name);
        }
        assert!(schema("nope").is_none());
        assert!(schema("ddpg_pendulum_noisy").is_none());
    }

    #[test]
    fn shapes_follow_issue_3() {
        let b = schema("branin").unwrap().vector.unwrap();
        assert_eq!((b.min, b.max), (2, Some(2)));
        let r = schema("rosenbrock_noisy").unwrap();
        assert_eq!(r.vector.as_ref().unwrap().min, 2);
        assert_eq!(r.params[0].name, "noise_sd");
        assert_eq!(r.params[0].default, Some(Value::Num(1.0)));
        let d = schema("ddpg_pendulum").unwrap();
        let gamma = d.params.iter().find(|p| p.name == "gamma").unwrap();
        assert!(
            matches!(gamma.kind, ParamKind::Numeric(dom) if !dom.contains(0.0) && dom.contains(1.0))
        );
        assert!(schema("command").unwrap().open);
    }
}
