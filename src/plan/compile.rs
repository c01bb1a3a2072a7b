//! From a spec file to a [`Plan`]: parse, check, compile (issue 2).
//!
//! PLACEHOLDER: `load` reports that the front end is missing; the signature is the contract
//! the CLI codes against.

use super::Plan;
use std::path::Path;

/// A spec that compiled.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub plan: Plan,
    /// The source text, for copying into a run folder.
    pub source: String,
    /// Warnings, rendered for the terminal (empty if none).
    pub warnings: String,
}

/// Why a spec did not compile.
#[derive(Debug, Clone)]
pub struct LoadFailure {
    /// True when the file could not be read (exit code 2), false for diagnostics (exit 1).
    pub io: bool,
    /// Every diagnostic, rendered for the terminal.
    pub rendered: String,
}

/// Reads, parses, checks and compiles a `.toml` or `.spot` spec.
pub fn load(path: &Path) -> Result<Loaded, LoadFailure> {
    Err(LoadFailure {
        io: true,
        rendered: format!("{}: the spec front end is not built yet", path.display()),
    })
}
