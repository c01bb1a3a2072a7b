//! Integration tests: one module per area (see `Cargo.toml`: `autotests = false`).

mod analysis;
mod command;
mod engine;
mod numerics;
mod report;
mod run_folder;
mod smoke;
