//! `ddpg_pendulum`: the Keras DDPG tutorial agent learning Gymnasium's Pendulum-v1.
//!
//! Placeholder: the environment and agent land with issue 4.

use super::{EvalError, Evaluation, Objective};
use crate::value::Params;

pub const NAME: &str = "ddpg_pendulum";

/// Gymnasium's `Pendulum-v1`, public so others can use the environment as a library.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pendulum {
    theta: f64,
    theta_dot: f64,
}

pub struct DdpgPendulum;

impl Objective for DdpgPendulum {
    fn evaluate(&self, _params: &Params, _seed: u64) -> Result<Evaluation, EvalError> {
        Err(EvalError::Failed(
            "ddpg_pendulum is not implemented yet".into(),
        ))
    }
}
