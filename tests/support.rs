//! Helpers shared by the integration test modules.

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
