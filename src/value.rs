//! Natural-scale parameter values: what an objective receives.
//!
//! The engine works in the tuning ("coded") scale, a plain `f64` per dimension. Only when a
//! candidate is handed to an objective is it decoded into [`Value`]s: integers rounded, factor
//! codes mapped to their levels, transformations applied. Keeping the two apart is what lets
//! the journal store both scales for every evaluation.

use indexmap::IndexMap;
use serde::{Deserialize, Serialize};
use std::fmt;

/// One parameter value in the natural scale.
///
/// Serialized untagged, so the JSON of a `Params` map reads `{"num_hidden": 64, "gamma": 0.93,
/// "activation": "swish"}`: integers stay integers, floats keep a decimal point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Value {
    Int(i64),
    Num(f64),
    Str(String),
}

impl Value {
    /// The value as a number, if it is one (integers widen to `f64`).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(*i as f64),
            Value::Num(x) => Some(*x),
            Value::Str(_) => None,
        }
    }

    /// The value as an integer: an `Int`, or a `Num` that holds an exact integer.
    pub fn as_i64(&self) -> Option<i64> {
        match self {
            Value::Int(i) => Some(*i),
            Value::Num(x) if x.fract() == 0.0 && x.abs() < 9.0e15 => Some(*x as i64),
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::Str(s) => Some(s),
            _ => None,
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Int(i) => write!(f, "{i}"),
            Value::Num(x) => write!(f, "{x}"),
            Value::Str(s) => write!(f, "{s}"),
        }
    }
}

/// A full set of named natural-scale parameters, in declaration order (tuned, then fixed, then
/// relative variables).
pub type Params = IndexMap<String, Value>;
