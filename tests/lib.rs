//! Integration tests: one module per area (see `Cargo.toml`: `autotests = false`).

mod analysis;
mod architecture;
mod cli_front;
mod cli_snapshots;
mod command;
mod diagnostics;
mod engine;
mod fuzz_parsers;
mod golden;
mod growth;
mod numerics;
mod pendulum;
mod r_worker;
mod report;
mod robust;
mod run_folder;
mod slurm;
mod smoke;
mod specs;
mod support;
mod ux;
