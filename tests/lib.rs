//! Integration tests: one module per area (see `Cargo.toml`: `autotests = false`).

mod command;
mod engine;
mod numerics;
mod smoke;
