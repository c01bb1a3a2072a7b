//! Integration tests: one module per area (see `Cargo.toml`: `autotests = false`).

mod cli_front;
mod diagnostics;
mod fuzz_parsers;
mod numerics;
mod smoke;
mod specs;
