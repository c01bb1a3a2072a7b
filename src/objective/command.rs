//! `command`: any external program, driven through a JSON-lines worker protocol.
//!
//! Placeholder: the protocol lands with issue 6.

use super::{BuildError, Context, Objective};
use crate::plan::Plan;

pub const NAME: &str = "command";

pub fn build(_plan: &Plan, _ctx: &Context) -> Result<Box<dyn Objective>, BuildError> {
    Err(BuildError::Unavailable {
        name: NAME.into(),
        reason: "not implemented yet".into(),
    })
}
