//! Helpers shared by the integration test modules.

use spotlang::value::{Params, Value};
use std::path::Path;
use std::process::{Command, Output, Stdio};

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

/// The binary, started from a temporary folder (never the repository root); an argument that
/// names a file of the repository is passed as its absolute path.
pub(crate) fn spotlang(args: &[&str]) -> Output {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let args: Vec<std::ffi::OsString> = args
        .iter()
        .map(|a| {
            let p = root.join(a);
            if !a.starts_with('-') && !a.is_empty() && p.exists() {
                p.into_os_string()
            } else {
                a.into()
            }
        })
        .collect();
    Command::new(env!("CARGO_BIN_EXE_spotlang"))
        .args(&args)
        .current_dir(std::env::temp_dir())
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs")
}

/// The binary, started in `cwd` (never the repository root), arguments as given.
pub(crate) fn spotlang_in(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spotlang"))
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs")
}

/// Asserts `got` is within a relative `rel` of `want` (an exact match when `want` is 0).
pub(crate) fn close(got: f64, want: f64, rel: f64, what: &str) {
    let tol = rel * want.abs().max(1e-300);
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} (|Δ| {:e})",
        (got - want).abs()
    );
}
