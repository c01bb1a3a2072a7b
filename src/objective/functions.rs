//! Classic test functions (sphere, Branin, Rosenbrock, Hartmann-6) and their noisy variants.
//!
//! Placeholder: the implementations land with the engine (issue 3).

use super::Objective;

pub const NAMES: &[&str] = &[
    "sphere",
    "sphere_noisy",
    "branin",
    "branin_noisy",
    "rosenbrock",
    "rosenbrock_noisy",
    "hartmann6",
    "hartmann6_noisy",
];

pub fn build(_name: &str) -> Option<Box<dyn Objective>> {
    None
}
