//! Helpers shared by the integration test modules.

use spotlang::value::{Params, Value};
use std::process::Command;

/// The interpreter behind `python3`, resolved once per call: a version-manager shim on PATH
/// starts slowly, the real executable does not.
pub(crate) fn python() -> String {
    Command::new("python3")
        .args(["-c", "import sys; print(sys.executable)"])
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "python3".into())
}

/// Parameters `x`, `n`, `act` of the worker fixtures (`common.py`, `r_helper_fn.R`), typed as
/// their specs declare them.
pub(crate) fn params(x: f64, n: i64, act: &str) -> Params {
    let mut p = Params::new();
    p.insert("x".into(), Value::Num(x));
    p.insert("n".into(), Value::Int(n));
    p.insert("act".into(), Value::Str(act.into()));
    p
}
