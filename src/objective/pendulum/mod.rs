//! `ddpg_pendulum`: the Keras DDPG tutorial agent learning Gymnasium's Pendulum-v1, in pure Rust.
//!
//! The objective is −mean(last 40 episode returns) after `max_episodes` episodes (smaller is
//! better), as the book's `run_ddpg`. One seed drives every random stream (weights, noise,
//! batches, resets), so an evaluation is a pure function of (params, seed).

pub mod adam;
pub mod agent;
pub mod buffer;
pub mod denormal;
pub mod env;
pub mod exp;
pub mod gemm;
pub mod layers;
pub mod nets;
pub mod ou;

pub use agent::{Config, Ddpg};
pub use env::Pendulum;
use layers::Activation;

use super::{EvalError, Evaluation, Objective, get_f64};
use crate::value::{Params, Value};

pub const NAME: &str = "ddpg_pendulum";

/// Largest accepted `num_hidden`: beyond it the networks' memory (≈ 12 H² floats) and time
/// stop making sense, and an absurd value must be an `Invalid` reply, not an abort.
pub const MAX_HIDDEN: i64 = 4096;

pub struct DdpgPendulum;

fn get_int(params: &Params, name: &str, default: i64) -> Result<i64, EvalError> {
    match params.get(name) {
        None => Ok(default),
        Some(v) => v
            .as_i64()
            .ok_or_else(|| EvalError::Invalid(format!("`{name}` must be an integer, got `{v}`"))),
    }
}

fn get_in(
    params: &Params,
    name: &str,
    default: f64,
    ok: impl Fn(f64) -> bool,
    domain: &str,
) -> Result<f64, EvalError> {
    let x = get_f64(params, name, Some(default))?;
    if x.is_finite() && ok(x) {
        Ok(x)
    } else {
        Err(EvalError::Invalid(format!(
            "`{name}` must be in {domain}, got {x}"
        )))
    }
}

/// Reads and checks the hyperparameters; missing ones take the tutorial's defaults.
pub fn config(params: &Params) -> Result<Config, EvalError> {
    let d = Config::default();
    let num_hidden = get_int(params, "num_hidden", d.num_hidden as i64)?;
    if !(1..=MAX_HIDDEN).contains(&num_hidden) {
        return Err(EvalError::Invalid(format!(
            "`num_hidden` must be in [1, {MAX_HIDDEN}], got {num_hidden}"
        )));
    }
    let max_episodes = get_int(params, "max_episodes", d.max_episodes as i64)?;
    if max_episodes < 1 {
        return Err(EvalError::Invalid(format!(
            "`max_episodes` must be at least 1, got {max_episodes}"
        )));
    }
    let activation = match params.get("activation") {
        None => d.activation,
        Some(Value::Str(s)) => Activation::hidden(s).ok_or_else(|| {
            EvalError::Invalid(format!(
                "`activation` must be one of relu, swish, sigmoid, got `{s}`"
            ))
        })?,
        Some(v) => {
            return Err(EvalError::Invalid(format!(
                "`activation` must be a name (relu, swish, sigmoid), got `{v}`"
            )));
        }
    };
    Ok(Config {
        num_hidden: num_hidden as usize,
        actor_lr: get_in(params, "actor_lr", d.actor_lr, |x| x > 0.0, "(0, ∞)")?,
        critic_lr: get_in(params, "critic_lr", d.critic_lr, |x| x > 0.0, "(0, ∞)")?,
        gamma: get_in(params, "gamma", d.gamma, |x| x > 0.0 && x <= 1.0, "(0, 1]")?,
        tau: get_in(params, "tau", d.tau, |x| x > 0.0 && x <= 1.0, "(0, 1]")?,
        activation,
        max_episodes: max_episodes as usize,
    })
}

impl Objective for DdpgPendulum {
    fn evaluate(&self, params: &Params, seed: u64) -> Result<Evaluation, EvalError> {
        let cfg = config(params)?;
        let returns = Ddpg::new(cfg, seed).train();
        let y = agent::objective(&returns);
        if !y.is_finite() {
            return Err(EvalError::Failed(format!(
                "the agent's returns are not finite (objective {y})"
            )));
        }
        Ok(Evaluation {
            y,
            info: Some(serde_json::json!({ "episode_returns": returns })),
        })
    }
}

#[cfg(test)]
mod gradcheck;
