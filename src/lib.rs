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
//! `tests/architecture.rs` checks on every `crate::` path: leaves (`span`, `numfmt`,
//! `moments`, `fsio`, [`value`], [`transform`], `expr`), then [`diagnostic`], [`syntax`],
//! [`executor`], [`plan`], [`objective`], [`check`], [`frontend`] (the driver: read → parse →
//! check → compile), [`exec`], [`design`], [`optim`], [`surrogate`], [`journal`], [`engine`],
//! [`analysis`], [`report`] and [`cli`] on top.
//!
//! Nothing downstream of [`plan`] sees source text; nothing upstream of [`engine`] evaluates
//! anything.
//!
//! The public surface is what the binary, the benches and the tests use: the modules declared
//! `pub` below, and [`Span`], [`Expr`] (with its operators and [`EvalError`]) re-exported here
//! from the crate-private leaves. The leaves that only the crate itself uses (`numfmt`,
//! `moments`, `fsio`) stay private, so changing them breaks no caller outside.
//!
//! The numerical parts the engine drives live in [`design`], [`surrogate`] and
//! [`optim`]; objectives (test functions, the DDPG pendulum agent, external programs) in
//! [`objective`]; parallel evaluation in [`exec`].

// Two `map_unwrap_or` sites in `analysis::stats` are left to its owner (`cargo clippy --fix`).
#[allow(clippy::map_unwrap_or)]
pub mod analysis;
pub mod check;
pub mod cli;
pub mod design;
pub mod diagnostic;
pub mod engine;
pub mod exec;
pub mod executor;
pub(crate) mod expr;
pub mod frontend;
pub(crate) mod fsio;
pub mod journal;
pub(crate) mod moments;
pub(crate) mod numfmt;
pub mod objective;
pub mod optim;
pub mod plan;
pub mod report;
pub mod simd;
pub(crate) mod span;
pub mod surrogate;
pub mod syntax;
pub mod transform;
pub mod value;

pub use expr::{BinOp, EvalError, Expr, Func};
pub use objective::pendulum::Pendulum;
pub use plan::Plan;
pub use span::Span;
