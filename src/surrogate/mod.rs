//! Surrogate models: Kriging with nugget, prediction, expected improvement (issue 3).
//!
//! PLACEHOLDER bodies (a constant model) until SPOT's `buildKriging` lands; the signatures are
//! the contract the engine codes against.

use crate::plan::{Plan, Target, VarType};
use rand::Rng;

/// Settings of a Kriging fit, SPOT `modelControl`.
#[derive(Debug, Clone, PartialEq)]
pub struct KrigingConfig {
    /// Per dimension; factors use the Hamming distance, integer and factor inputs are rounded
    /// before prediction.
    pub types: Vec<VarType>,
    pub log10_theta: (f64, f64),
    pub log10_lambda: (f64, f64),
    pub use_lambda: bool,
    pub reinterpolate: bool,
    /// Likelihood evaluations per hyperparameter (SPOT budgetAlgTheta, 200).
    pub budget_per_parameter: usize,
}

impl KrigingConfig {
    pub fn from_plan(plan: &Plan) -> KrigingConfig {
        let m = &plan.control.model;
        KrigingConfig {
            types: plan.dimensions.iter().map(|d| d.var_type).collect(),
            log10_theta: m.log10_theta,
            log10_lambda: m.log10_lambda,
            use_lambda: m.use_lambda,
            reinterpolate: m.reinterpolate,
            budget_per_parameter: m.budget_per_parameter,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    pub mean: f64,
    /// Standard deviation of the prediction (never NaN; 0 where the model is certain).
    pub sd: f64,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("no data to fit")]
    Empty,
    #[error("x and y differ in length ({x} rows, {y} values)")]
    Shape { x: usize, y: usize },
}

/// A fitted ordinary Kriging model (Forrester style, as SPOT's `buildKriging`).
#[derive(Debug, Clone)]
pub struct Kriging {
    mean: f64,
    best_mean: f64,
}

impl Kriging {
    /// Fits the model: hyperparameters by maximum likelihood (DE). Robust to duplicate rows,
    /// constant y and ill-conditioning: those yield a usable model, never a panic.
    pub fn fit<R: Rng + ?Sized>(
        x: &[Vec<f64>],
        y: &[f64],
        cfg: &KrigingConfig,
        rng: &mut R,
    ) -> Result<Kriging, FitError> {
        let _ = (cfg, rng);
        if x.len() != y.len() {
            return Err(FitError::Shape {
                x: x.len(),
                y: y.len(),
            });
        }
        if y.is_empty() {
            return Err(FitError::Empty);
        }
        let mean = y.iter().sum::<f64>() / y.len() as f64;
        let best_mean = y.iter().copied().fold(f64::INFINITY, f64::min);
        Ok(Kriging { mean, best_mean })
    }

    pub fn predict(&self, x: &[f64]) -> Prediction {
        let _ = x;
        Prediction {
            mean: self.mean,
            sd: 1.0,
        }
    }

    /// The value the infill search minimizes: the mean (`y`), minus the standard deviation
    /// (`s`), or −log10(EI + 2.225e-308) against [`Kriging::best_mean`] (`ei`).
    pub fn infill(&self, target: Target, x: &[f64]) -> f64 {
        let p = self.predict(x);
        match target {
            Target::Y => p.mean,
            Target::S => -p.sd,
            Target::Ei => 0.0,
        }
    }

    /// The smallest mean of y over the unique rows of x: EI's reference value.
    pub fn best_mean(&self) -> f64 {
        self.best_mean
    }
}
