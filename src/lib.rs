//! spotlang: a declarative experiment-spec language and interpreter for SPOT-style tuning.
//!
//! The pipeline, as data flows through it (the code's dependencies are the layers below):
//!
//! ```text
//!  spec.toml ─┐
//!             ├─ syntax ─► check ─► plan ─► engine ─► journal ─► analysis ─► report
//!  spec.spot ─┘  (AST,     (diag-    (plain   (SPOT     (JSONL)   (validation, (CSV, JSON,
//!                 spans)    nostics)  data)    loop)               statistics)  SVG, HTML)
//! ```
//!
//! Dependencies point down a stack of layers that `ARCHITECTURE.md` lists and
//! `tests/architecture.rs` checks on every `crate::` path: leaves ([`span`], [`numfmt`],
//! [`moments`], [`fsio`], [`value`], [`transform`], [`expr`]), then [`diagnostic`], [`syntax`],
//! [`executor`], [`plan`], [`objective`], [`check`], [`frontend`] (the driver: read → parse →
//! check → compile), [`exec`], [`design`], [`optim`], [`surrogate`], [`journal`], [`engine`],
//! [`analysis`], [`report`] and [`cli`] on top.
//!
//! Nothing downstream of [`plan`] sees source text; nothing upstream of [`engine`] evaluates
//! anything. The numerical parts the engine drives live in [`design`], [`surrogate`] and
//! [`optim`]; objectives (test functions, the DDPG pendulum agent, external programs) in
//! [`objective`]; parallel evaluation in [`exec`].

// The statistics are moving into `analysis`; the lints below are fixed in that move.
#[allow(clippy::map_unwrap_or)]
pub mod analysis;
pub mod check;
pub mod cli;
pub mod design;
pub mod diagnostic;
pub mod engine;
pub mod exec;
pub mod executor;
pub mod expr;
pub mod frontend;
pub mod fsio;
pub mod journal;
pub mod moments;
pub mod numfmt;
pub mod objective;
pub mod optim;
pub mod plan;
pub mod report;
pub mod simd;
pub mod span;
pub mod surrogate;
pub mod syntax;
pub mod transform;
pub mod value;

pub use objective::pendulum::Pendulum;
pub use plan::Plan;
