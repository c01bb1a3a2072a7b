//! After tuning: the best configuration, the validation runs (best vs. default) and the
//! statistics of the book's severity analysis.

pub mod best;
pub mod describe;
pub mod stats;
pub mod validation;

pub use validation::validate;

#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    #[error("{0}")]
    Io(#[from] std::io::Error),
    #[error("{0}")]
    Invalid(String),
}
