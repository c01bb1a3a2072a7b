//! Surrogate models: Kriging with nugget, prediction, expected improvement.
//!
//! [`Kriging`] is SPOT's `buildKriging` (Forrester-style ordinary Kriging, in SPOT's R sources):
//! - x scaled per column by the data's own min and max (a constant column by min − 0.5 and
//!   max + 0.5); y raw;
//! - Gaussian kernel `Ψ_ij = exp(−Σ θ_l d_l²)`, one θ per dimension, Hamming distance for
//!   factors, nugget `λ` on the diagonal when `use_lambda`;
//! - hyperparameters `[log10 θ, log10 λ]` by maximum likelihood ([`likelihood`]) with SPOT's
//!   `optimDE` settings: NP = 10·n_par, budget 200·n_par (19 generations);
//! - prediction `ŷ = μ̂ + ψᵀΨ⁻¹(y − 1μ̂)` and either `s² = σ̂²(1 + λ − ψᵀΨ⁻¹ψ)`
//!   (`reinterpolate = false`) or Forrester's re-interpolation `s² = σ̂²_ri(1 − ψᵀΨ_B⁻¹ψ)` with
//!   `Ψ_B = Ψ − λI + ε I`, `σ̂²_ri = (y − 1μ̂)ᵀΨ⁻¹Ψ_BΨ⁻¹(y − 1μ̂)/n`; `s = sqrt(|s²|)`;
//!   Ψ_B⁻¹ by LU, by the pseudo-inverse (MASS `ginv` tolerance) where R's `solve` refuses
//!   (rcond < ε), and Ψ⁻¹ as last resort, as SPOT;
//! - inputs to predict rounded on integer/factor dimensions (R `round`, half to even);
//! - EI against the best mean over unique x, minimized as −log10(EI + 2.225e-308).
//!
//! Known SPOT quirks reproduced: the μ̂-uncertainty term of the variance is omitted; with
//! λ > 0 the mean does not interpolate; the scaling follows the data range, so the model's
//! x scale changes from one iteration to the next.
//!
//! Deliberate deviations (all where SPOT would stop with an error or produce NaN):
//! - where the best hyperparameters give no usable Ψ (SPOT: "buildKriging failed to produce a
//!   valid correlation matrix"), λ is raised a decade at a time (from 1e-12 when the nugget is
//!   off) until Ψ is well conditioned; [`Kriging::guard`] says so;
//!   should even λ = 1e6 not help (never seen), the model is the constant mean;
//! - constant y (σ̂² = 0) yields a valid constant model with s = 0 (SPOT's likelihood is
//!   n·ln 0 = −∞, penalized to 1e4 everywhere, and the final fit stops with that error);
//! - y or x with NaN/Inf is refused ([`FitError::NonFinite`]): failures are imputed first (D5);
//! - a non-finite variance (only from non-finite input) is reported as sd = 0;
//! - EI guards, see [`ei`]; the likelihood's penalty base, rcond estimate and its exact
//!   short-cut, see [`likelihood`];
//! - Ψ's entries come from a vectorized exp accurate to a few ulp ([`linalg::exp_neg`]);
//!   arguments beyond 708 give 3e-308 instead of a subnormal or 0.
//!
//! Performance (not a deviation): the MLE's DE evaluates its population in parallel (rayon)
//! for n ≥ [`PARALLEL_MIN_N`]; bit-identical to the sequential order, because every evaluation
//! is a pure function of its parameters and DE draws all random numbers before a generation
//! is evaluated (tested). `RAYON_NUM_THREADS=1` turns it off. The kernels (Ψ, Cholesky,
//! solves, exp) pick AVX-512 or AVX2/FMA at run time, so the last bits of a fit may differ
//! between machines with different instructions, never between runs on one machine.

pub mod ei;
pub mod gp;
pub mod likelihood;
pub mod linalg;
pub mod matern;
pub mod warp;

use crate::optim::{self, DeConfig};
use crate::plan::{Plan, Target, VarType};
use likelihood::{Distances, Workspace};
use rand::Rng;
use rayon::prelude::*;

/// Below this many rows the MLE evaluates its population sequentially: the benchmark's
/// busiest-thread CPU time shows two threads gaining 1.7–2× from n = 150 on (AVX-512
/// kernels), but nothing at n = 60 (0.94×), not worth a synchronization per generation.
pub const PARALLEL_MIN_N: usize = 100;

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
    /// With the nugget on: fit the replicates of one x as one row (their mean, nugget
    /// λ / count, their scatter in the likelihood; [`likelihood::Groups`]). Off in SPOT.
    pub group_replicates: bool,
    /// Warm fits (`model.warm_fit`): with a previous fit's hyperparameters at hand, the
    /// likelihood is searched locally from them (Nelder–Mead) until the rows have grown by
    /// this fraction since the last full DE search, which then runs again. 0: every fit is a
    /// full search (SPOT).
    pub warm_fit: f64,
}

/// What one fit hands the next ([`Surrogate::fit`]): the hyperparameters it chose (Kriging:
/// log10 θ and, with the nugget, log10 λ; the GP: its log-parameters) and, for Kriging, the
/// rows of the last full likelihood search. A resumed run rebuilds it by replaying its
/// proposals.
#[derive(Debug, Clone, PartialEq)]
pub struct WarmStart {
    pub params: Vec<f64>,
    pub full_search_rows: usize,
}

/// Likelihood evaluations per hyperparameter of a warm fit's local search.
pub const WARM_FIT_BUDGET_PER_PARAMETER: usize = 20;

pub use crate::plan::WARM_FIT_MIN_ROWS;

impl KrigingConfig {
    pub fn from_plan(plan: &Plan) -> KrigingConfig {
        let m = &plan.control.model;
        KrigingConfig {
            types: plan.types(),
            log10_theta: m.log10_theta,
            log10_lambda: m.log10_lambda,
            use_lambda: m.use_lambda,
            reinterpolate: m.reinterpolate,
            budget_per_parameter: m.budget_per_parameter,
            group_replicates: m.group_replicates,
            warm_fit: m.warm_fit,
        }
    }

    /// SPOT's `buildKriging` defaults for `types` (reinterpolation on, as in SPOT).
    pub fn spot(types: Vec<VarType>) -> KrigingConfig {
        KrigingConfig {
            types,
            log10_theta: (-4.0, 2.0),
            log10_lambda: (-6.0, 0.0),
            use_lambda: true,
            reinterpolate: true,
            budget_per_parameter: 200,
            group_replicates: false,
            warm_fit: 0.0,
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
    #[error("row {row} of x has {got} coordinates, expected {expected}")]
    Dimension {
        row: usize,
        expected: usize,
        got: usize,
    },
    #[error("value {index} of y or x is not a finite number (impute failures before fitting)")]
    NonFinite { index: usize },
}

/// Re-interpolation parts (Forrester): `σ̂²_ri` and Ψ_B⁻¹ (row-major).
#[derive(Debug, Clone)]
struct Reinterpolation {
    sigma2: f64,
    psi_b_inv: Vec<f64>,
}

/// A fitted ordinary Kriging model (Forrester style, as SPOT's `buildKriging`).
#[derive(Debug, Clone)]
pub struct Kriging {
    types: Vec<VarType>,
    n: usize,
    k: usize,
    x_min: Vec<f64>,
    x_range: Vec<f64>,
    /// Scaled inputs, dimension-major (`cols[l·n + i]`, as [`Distances`] lays them out), so
    /// a prediction sums each dimension's terms over all rows in one vectorizable sweep.
    cols: Vec<f64>,
    /// Which dimensions are factors (Hamming distance).
    factor: Vec<bool>,
    log10_theta: Vec<f64>,
    theta: Vec<f64>,
    log10_lambda: f64,
    lambda: f64,
    mu: f64,
    sigma2: f64,
    neg_ln_like: f64,
    /// Cholesky factor of Ψ, column-major lower (the storage of [`linalg`]).
    chol: Vec<f64>,
    /// Ψ⁻¹(y − 1μ̂).
    alpha: Vec<f64>,
    reinterp: Option<Reinterpolation>,
    best_mean: f64,
    evaluations: usize,
    guard: Option<String>,
    /// The data's best rows by y (tuning scale), best first (see [`incumbents`]).
    incumbents: Vec<Vec<f64>>,
    /// The likelihood search's best point (log10 θ, then log10 λ where fitted) before any
    /// guard raised the nugget: the next warm fit's start. Empty without a search.
    searched: Vec<f64>,
    /// Rows of the last full likelihood search (this fit's, or the warm start's).
    full_search_rows: usize,
}

/// Rows the second search (`optim::multistart`) starts around.
pub const INCUMBENTS: usize = 5;

/// The distinct rows of `x` with the smallest `y`, best first (first on ties), at most
/// [`INCUMBENTS`]: where the second search perturbs and descends from.
pub fn incumbents(x: &[Vec<f64>], y: &[f64]) -> Vec<Vec<f64>> {
    let mut order: Vec<usize> = (0..x.len().min(y.len())).collect();
    order.sort_by(|a, b| y[*a].total_cmp(&y[*b]).then(a.cmp(b)));
    let mut out: Vec<Vec<f64>> = Vec::new();
    for i in order {
        if out.len() == INCUMBENTS {
            break;
        }
        if !out.contains(&x[i]) {
            out.push(x[i].clone());
        }
    }
    out
}

impl Kriging {
    /// The data's best rows by y, tuning scale, best first (at most [`INCUMBENTS`]).
    pub fn incumbents(&self) -> &[Vec<f64>] {
        &self.incumbents
    }

    /// Fits the model: hyperparameters by maximum likelihood (DE). Robust to duplicate rows,
    /// constant y and ill-conditioning: those yield a usable model, never a panic.
    pub fn fit<R: Rng + ?Sized>(
        x: &[Vec<f64>],
        y: &[f64],
        cfg: &KrigingConfig,
        rng: &mut R,
    ) -> Result<Kriging, FitError> {
        Self::fit_inner(x, y, cfg, rng, None, None)
    }

    /// [`Kriging::fit`] that may start from the previous fit ([`KrigingConfig::warm_fit`]):
    /// where `warm` holds hyperparameters of the same shape and the rows have grown by less
    /// than `warm_fit` since its last full search, the likelihood is minimized by a
    /// Nelder–Mead search from them ([`WARM_FIT_BUDGET_PER_PARAMETER`] evaluations per
    /// hyperparameter, no random numbers); otherwise by the full DE. The next fit's warm start
    /// is [`Kriging::warm_start`].
    pub fn fit_warm<R: Rng + ?Sized>(
        x: &[Vec<f64>],
        y: &[f64],
        cfg: &KrigingConfig,
        rng: &mut R,
        warm: Option<&WarmStart>,
    ) -> Result<Kriging, FitError> {
        Self::fit_inner(x, y, cfg, rng, None, warm)
    }

    /// [`Kriging::fit`] with the MLE's parallelism forced on or off (`None`: by n). The
    /// result is the same either way; this exists for tests and benchmarks.
    pub fn fit_with<R: Rng + ?Sized>(
        x: &[Vec<f64>],
        y: &[f64],
        cfg: &KrigingConfig,
        rng: &mut R,
        parallel: Option<bool>,
    ) -> Result<Kriging, FitError> {
        Self::fit_inner(x, y, cfg, rng, parallel, None)
    }

    fn fit_inner<R: Rng + ?Sized>(
        x: &[Vec<f64>],
        y: &[f64],
        cfg: &KrigingConfig,
        rng: &mut R,
        parallel: Option<bool>,
        warm: Option<&WarmStart>,
    ) -> Result<Kriging, FitError> {
        let prep = Prepared::new(x, y, cfg)?;
        let (n, k) = (prep.n, prep.k);
        let n_par = k + usize::from(cfg.use_lambda);
        let mut lower = vec![cfg.log10_theta.0; k];
        let mut upper = vec![cfg.log10_theta.1; k];
        if cfg.use_lambda {
            lower.push(cfg.log10_lambda.0);
            upper.push(cfg.log10_lambda.1);
        }
        // A warm start of the right shape, inside the bounds, and rows not yet grown past
        // the fraction that calls for a full search again.
        let local_from = warm.filter(|w| {
            cfg.warm_fit > 0.0
                && n >= WARM_FIT_MIN_ROWS
                && w.params.len() == n_par
                && w.params
                    .iter()
                    .zip(lower.iter().zip(&upper))
                    .all(|(p, (l, u))| p.is_finite() && (*l..=*u).contains(p))
                && (n as f64) < w.full_search_rows as f64 * (1.0 + cfg.warm_fit)
        });
        let penval = prep.penval;
        let groups = prep.groups.as_ref();
        let y = &prep.y[..];
        let parallel = parallel.unwrap_or(n >= PARALLEL_MIN_N) && local_from.is_none();
        let dist = &prep.dist;
        let use_lambda = cfg.use_lambda;
        let mut seq_ws = Workspace::new(n);
        // One workspace per rayon thread, reused for the whole fit (a fresh n² buffer per
        // task would cost more than it saves); each thread only ever locks its own slot.
        let pool: Vec<std::sync::Mutex<Workspace>> = if parallel {
            (0..rayon::current_num_threads().max(1))
                .map(|_| std::sync::Mutex::new(Workspace::new(n)))
                .collect()
        } else {
            Vec::new()
        };
        let mut objective = |pts: &[Vec<f64>], out: &mut [f64]| {
            if parallel {
                pts.par_iter().zip(out.par_iter_mut()).for_each(|(p, o)| {
                    let slot = rayon::current_thread_index().unwrap_or(0) % pool.len();
                    let mut ws = match pool[slot].lock() {
                        Ok(g) => g,
                        // A panic elsewhere poisoned it; the buffers are overwritten anyway.
                        Err(e) => e.into_inner(),
                    };
                    *o = likelihood::evaluate_grouped(
                        dist, y, p, use_lambda, penval, groups, &mut ws,
                    )
                    .neg_ln_like;
                });
            } else {
                for (p, o) in pts.iter().zip(out.iter_mut()) {
                    *o = likelihood::evaluate_grouped(
                        dist,
                        y,
                        p,
                        use_lambda,
                        penval,
                        groups,
                        &mut seq_ws,
                    )
                    .neg_ln_like;
                }
            }
        };
        let (best, evaluations, full_search_rows) = match local_from {
            Some(w) => {
                let mut start = [0.0];
                objective(std::slice::from_ref(&w.params), &mut start);
                let p = optim::nelder_mead(
                    &mut objective,
                    &w.params,
                    start[0],
                    &lower,
                    &upper,
                    WARM_FIT_BUDGET_PER_PARAMETER * n_par,
                );
                (p.x, p.evaluations + 1, w.full_search_rows)
            }
            None => {
                let de_cfg = DeConfig::spot(n_par, cfg.budget_per_parameter * n_par);
                let res = optim::de_batch(&mut objective, &lower, &upper, &de_cfg, rng);
                (res.x, res.evaluations, n)
            }
        };
        let log10_lambda = if cfg.use_lambda {
            best[k]
        } else {
            f64::NEG_INFINITY
        };
        let mut model = prep.finish(&best[..k], log10_lambda, cfg)?;
        model.evaluations = evaluations;
        model.searched = best;
        model.full_search_rows = full_search_rows;
        Ok(model)
    }

    /// What the next fit starts from: the fitted hyperparameters as the likelihood search
    /// saw them (log10 θ, then log10 λ where the nugget is fitted) and the rows of the last
    /// full search.
    pub fn warm_start(&self) -> WarmStart {
        WarmStart {
            params: self.searched.clone(),
            full_search_rows: self.full_search_rows,
        }
    }

    /// The model at given hyperparameters (no likelihood search): log10 θ per dimension and
    /// log10 λ (ignored unless `cfg.use_lambda`).
    pub fn with_hyperparameters(
        x: &[Vec<f64>],
        y: &[f64],
        cfg: &KrigingConfig,
        log10_theta: &[f64],
        log10_lambda: f64,
    ) -> Result<Kriging, FitError> {
        let prep = Prepared::new(x, y, cfg)?;
        if log10_theta.len() != prep.k {
            return Err(FitError::Dimension {
                row: 0,
                expected: prep.k,
                got: log10_theta.len(),
            });
        }
        let l = if cfg.use_lambda {
            log10_lambda
        } else {
            f64::NEG_INFINITY
        };
        prep.finish(log10_theta, l, cfg)
    }

    /// SPOT's NegLnLike (with its penalties) at `params = [log10 θ_1..k, (log10 λ)]`.
    pub fn neg_ln_like_at(
        x: &[Vec<f64>],
        y: &[f64],
        cfg: &KrigingConfig,
        params: &[f64],
    ) -> Result<f64, FitError> {
        let prep = Prepared::new(x, y, cfg)?;
        let need = prep.k + usize::from(cfg.use_lambda);
        if params.len() != need {
            return Err(FitError::Dimension {
                row: 0,
                expected: need,
                got: params.len(),
            });
        }
        let mut ws = Workspace::new(prep.n);
        Ok(likelihood::evaluate_grouped(
            &prep.dist,
            &prep.y,
            params,
            cfg.use_lambda,
            prep.penval,
            prep.groups.as_ref(),
            &mut ws,
        )
        .neg_ln_like)
    }

    pub fn predict(&self, x: &[f64]) -> Prediction {
        let mut psi = vec![0.0; self.n];
        let mut work = vec![0.0; self.n];
        self.predict_into(x, &mut psi, &mut work)
    }

    /// Predictions for many points; parallel over points for large batches (the values do
    /// not depend on it). Points go two at a time, so that the variances' forward sweeps
    /// share each pass over the factor ([`linalg::forward2`], which gives each sweep the bits
    /// of [`linalg::forward`]): a prediction's value does not depend on its partner.
    pub fn predict_many(&self, xs: &[Vec<f64>]) -> Vec<Prediction> {
        let n = self.n;
        let pairs = |bufs: &mut [Vec<f64>; 4], pair: &[Vec<f64>]| -> Vec<Prediction> {
            let [psi1, work1, psi2, work2] = bufs;
            match pair {
                [a, b] => self
                    .predict_pair_into([a, b], [psi1, psi2], [work1, work2])
                    .to_vec(),
                _ => pair
                    .iter()
                    .map(|x| self.predict_into(x, psi1, work1))
                    .collect(),
            }
        };
        let fresh = || [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        if xs.len() * n * n < 4_000_000 {
            let mut bufs = fresh();
            return xs.chunks(2).flat_map(|p| pairs(&mut bufs, p)).collect();
        }
        xs.par_chunks(2)
            .with_min_len(8)
            .map_init(fresh, |bufs, p| pairs(bufs, p))
            .flatten_iter()
            .collect()
    }

    /// [`Kriging::predict_into`] for two points, their variances' sweeps in one pass.
    fn predict_pair_into(
        &self,
        xs: [&[f64]; 2],
        psi: [&mut Vec<f64>; 2],
        work: [&mut Vec<f64>; 2],
    ) -> [Prediction; 2] {
        let [p1, p2] = psi;
        let [w1, w2] = work;
        if self.reinterp.is_some() {
            return [
                self.predict_into(xs[0], p1, w1),
                self.predict_into(xs[1], p2, w2),
            ];
        }
        let n = self.n;
        let m1 = self.correlations_into(xs[0], p1);
        let m2 = self.correlations_into(xs[1], p2);
        w1[..n].copy_from_slice(&p1[..n]);
        w2[..n].copy_from_slice(&p2[..n]);
        linalg::forward2(&self.chol, n, &mut w1[..n], &mut w2[..n]);
        [
            Self::prediction(m1, self.swept_variance(&w1[..n])),
            Self::prediction(m2, self.swept_variance(&w2[..n])),
        ]
    }

    /// s² from `w = L⁻¹ψ`, the forward sweep of the correlations (the model without
    /// re-interpolation).
    fn swept_variance(&self, w: &[f64]) -> f64 {
        self.sigma2 * (1.0 + self.lambda - linalg::dot(w, w))
    }

    /// ψ, the correlations of `x` with the n data rows, into `psi[..n]`, and the mean
    /// prediction there.
    fn correlations_into(&self, x: &[f64], psi: &mut [f64]) -> f64 {
        let (n, k) = (self.n, self.k);
        let mut xt = [0.0f64; 64];
        let mut xt_vec;
        let xt: &mut [f64] = if k <= 64 {
            &mut xt[..k]
        } else {
            xt_vec = vec![0.0; k];
            &mut xt_vec
        };
        for (l, t) in xt.iter_mut().enumerate() {
            let mut v = x.get(l).copied().unwrap_or(f64::NAN);
            if self.types.get(l).is_some_and(|t| *t != VarType::Numeric) {
                v = v.round_ties_even();
            }
            *t = (v - self.x_min[l]) / self.x_range[l];
        }
        // Σ_l θ_l d_l², dimension by dimension: each row's terms are added in the order l = 0, 1,
        // …, k − 1 from 0, as a row-by-row loop adds them, so the sums keep their bits.
        let psi = &mut psi[..n];
        psi.fill(0.0);
        for (l, &xl) in xt.iter().enumerate() {
            let t = self.theta[l];
            let col = &self.cols[l * n..(l + 1) * n];
            if self.factor[l] {
                for (p, c) in psi.iter_mut().zip(col) {
                    *p += t * if xl == *c { 0.0 } else { 1.0 };
                }
            } else {
                for (p, c) in psi.iter_mut().zip(col) {
                    let d = xl - *c;
                    *p += t * (d * d);
                }
            }
        }
        linalg::exp_neg(psi);
        self.mu + linalg::dot(psi, &self.alpha)
    }

    /// The prediction from its mean and variance (a negative rounding of s² taken by its
    /// absolute value, a non-finite sd as 0).
    fn prediction(mean: f64, s2: f64) -> Prediction {
        let sd = s2.abs().sqrt();
        Prediction {
            mean,
            sd: if sd.is_finite() { sd } else { 0.0 },
        }
    }

    fn predict_into(&self, x: &[f64], psi: &mut [f64], work: &mut [f64]) -> Prediction {
        let n = self.n;
        let mean = self.correlations_into(x, psi);
        let psi = &psi[..n];
        let s2 = match &self.reinterp {
            Some(ri) => {
                // q = Σ_i ψ_i · (row i of Ψ_B⁻¹ · ψ), each row's dot product as `linalg::dot`.
                let work = &mut work[..n];
                linalg::row_dots(&ri.psi_b_inv, n, psi, work);
                let mut q = 0.0;
                for i in 0..n {
                    q += psi[i] * work[i];
                }
                ri.sigma2 * (1.0 - q)
            }
            None => {
                work.copy_from_slice(psi);
                linalg::forward(&self.chol, n, work);
                self.swept_variance(work)
            }
        };
        Self::prediction(mean, s2)
    }

    /// The value the infill search minimizes: the mean (`y`), minus the standard deviation
    /// (`s`), or −log10(EI + 2.225e-308) against [`Kriging::best_mean`] (`ei`).
    pub fn infill(&self, target: Target, x: &[f64]) -> f64 {
        Self::infill_value(target, self.predict(x), self.best_mean)
    }

    /// [`Kriging::infill`] for many points at once.
    pub fn infill_many(&self, target: Target, xs: &[Vec<f64>]) -> Vec<f64> {
        self.predict_many(xs)
            .into_iter()
            .map(|p| Self::infill_value(target, p, self.best_mean))
            .collect()
    }

    /// The fitted θ in the units of the inputs: the kernel is exp(−Σ w_l d_l²) with d_l the
    /// difference of two (rounded) coordinates, or for a factor 0 or 1 (its w_l is θ_l).
    /// This lets a caller keep a correlation neighbourhood after the model is gone.
    pub fn kernel_weights(&self) -> Vec<f64> {
        kernel_weights(&self.theta, &self.x_range, &self.types)
    }

    fn infill_value(target: Target, p: Prediction, best: f64) -> f64 {
        match target {
            Target::Y => p.mean,
            Target::S => -p.sd,
            Target::Ei => ei::neg_log10_ei(p.mean, p.sd, best),
        }
    }

    /// The smallest mean of y over the unique rows of x: EI's reference value.
    pub fn best_mean(&self) -> f64 {
        self.best_mean
    }

    /// Fitted log10 θ per dimension.
    pub fn log10_theta(&self) -> &[f64] {
        &self.log10_theta
    }
    /// Fitted θ per dimension (linear scale).
    pub fn theta(&self) -> &[f64] {
        &self.theta
    }
    /// Nugget λ (0 when the nugget is off).
    pub fn lambda(&self) -> f64 {
        self.lambda
    }
    /// log10 λ (−∞ when the nugget is off, as SPOT's `Lambda`).
    pub fn log10_lambda(&self) -> f64 {
        self.log10_lambda
    }
    /// μ̂.
    pub fn mu(&self) -> f64 {
        self.mu
    }
    /// σ̂² (of the regression model; the re-interpolated one is [`Kriging::sigma2_reinterpolated`]).
    pub fn sigma2(&self) -> f64 {
        self.sigma2
    }
    /// σ̂²_ri when the model re-interpolates.
    pub fn sigma2_reinterpolated(&self) -> Option<f64> {
        self.reinterp.as_ref().map(|r| r.sigma2)
    }
    /// NegLnLike at the fitted hyperparameters (n·ln σ̂² + ln|Ψ|; 1e4 for constant y).
    pub fn neg_ln_like(&self) -> f64 {
        self.neg_ln_like
    }
    /// Likelihood evaluations spent by the fit (0 for [`Kriging::with_hyperparameters`]).
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }
    /// Rows of the fit: the evaluations, or the distinct configurations where replicates
    /// were grouped.
    pub fn len(&self) -> usize {
        self.n
    }
    /// Never true: a model has at least one row.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// Set when the fit had to deviate from SPOT to produce a usable model (the nugget was
    /// raised); says how.
    pub fn guard(&self) -> Option<&str> {
        self.guard.as_deref()
    }
}

/// Validated, scaled data with its distance tensor: everything a fit needs before θ.
struct Prepared {
    n: usize,
    k: usize,
    types: Vec<VarType>,
    x_min: Vec<f64>,
    x_range: Vec<f64>,
    y: Vec<f64>,
    dist: Distances,
    best_mean: f64,
    incumbents: Vec<Vec<f64>>,
    /// SPOT's penalty base of all the evaluations.
    penval: f64,
    /// Set where replicates were grouped: `y` then holds the row means.
    groups: Option<likelihood::Groups>,
}

impl Prepared {
    fn new(x: &[Vec<f64>], y: &[f64], cfg: &KrigingConfig) -> Result<Prepared, FitError> {
        if x.len() != y.len() {
            return Err(FitError::Shape {
                x: x.len(),
                y: y.len(),
            });
        }
        if y.is_empty() {
            return Err(FitError::Empty);
        }
        let k = x[0].len();
        for (row, p) in x.iter().enumerate() {
            if p.len() != k {
                return Err(FitError::Dimension {
                    row,
                    expected: k,
                    got: p.len(),
                });
            }
            if p.iter().any(|v| !v.is_finite()) {
                return Err(FitError::NonFinite { index: row });
            }
        }
        if let Some(index) = y.iter().position(|v| !v.is_finite()) {
            return Err(FitError::NonFinite { index });
        }
        let penval = likelihood::penalty_base(y);
        let members = distinct_rows(x);
        let best_mean = best_mean_over_unique(&members, y);
        let incumbents = incumbents(x, y);
        let grouped = if cfg.group_replicates && cfg.use_lambda {
            group_replicates(x, y, &members)
        } else {
            None
        };
        let (rows, groups) = match grouped {
            Some((gx, gy, g)) => (Some((gx, gy)), Some(g)),
            None => (None, None),
        };
        let (x, y): (&[Vec<f64>], &[f64]) = match &rows {
            Some((gx, gy)) => (gx, gy),
            None => (x, y),
        };
        let n = y.len();
        let mut types = cfg.types.clone();
        types.resize(k, VarType::Numeric);
        // normalizeMatrix: data min/max per column; a constant column maps to 0.5.
        let mut x_min = vec![f64::INFINITY; k];
        let mut x_max = vec![f64::NEG_INFINITY; k];
        for p in x {
            for l in 0..k {
                x_min[l] = x_min[l].min(p[l]);
                x_max[l] = x_max[l].max(p[l]);
            }
        }
        let mut x_range = vec![0.0; k];
        for l in 0..k {
            let r = x_max[l] - x_min[l];
            if r == 0.0 {
                x_min[l] -= 0.5;
                x_range[l] = 1.0;
            } else {
                x_range[l] = r;
            }
        }
        let mut xs = vec![0.0; n * k];
        for (i, p) in x.iter().enumerate() {
            for l in 0..k {
                xs[i * k + l] = (p[l] - x_min[l]) / x_range[l];
            }
        }
        let dist = Distances::new(&xs, n, k, &types);
        Ok(Prepared {
            n,
            k,
            types,
            x_min,
            x_range,
            y: y.to_vec(),
            dist,
            best_mean,
            incumbents,
            penval,
            groups,
        })
    }

    /// The model at the given hyperparameters, raising λ where Ψ is unusable (module docs).
    fn finish(
        self,
        log10_theta: &[f64],
        log10_lambda: f64,
        cfg: &KrigingConfig,
    ) -> Result<Kriging, FitError> {
        let (n, k) = (self.n, self.k);
        let mut ws = Workspace::new(n);
        let mut guard = None;
        let mut l10 = log10_lambda;
        let mut use_lambda = cfg.use_lambda;
        let mut params: Vec<f64> = log10_theta.to_vec();
        params.push(l10);
        let groups = self.groups.as_ref();
        let mut lk = likelihood::evaluate_grouped(
            &self.dist, &self.y, &params, use_lambda, 1e8, groups, &mut ws,
        );
        let usable = |lk: &likelihood::Likelihood| {
            (lk.penalty.is_none() || lk.penalty == Some(likelihood::Penalty::NonFinite))
                && lk.mu.is_finite()
                && lk.sigma2.is_finite()
        };
        if !usable(&lk) {
            // Raise the nugget a decade at a time; Ψ + λI with λ ≥ 1 is always usable.
            l10 = if l10.is_finite() {
                l10.floor() + 1.0
            } else {
                -12.0
            };
            use_lambda = true;
            loop {
                params[k] = l10;
                lk = likelihood::evaluate_grouped(
                    &self.dist, &self.y, &params, true, 1e8, groups, &mut ws,
                );
                if usable(&lk) || l10 >= 6.0 {
                    break;
                }
                l10 += 1.0;
            }
            guard = Some(format!(
                "the fitted hyperparameters gave an unusable correlation matrix; nugget raised to λ = 1e{l10}"
            ));
        }
        let lambda = if use_lambda { 10f64.powf(l10) } else { 0.0 };
        let theta: Vec<f64> = log10_theta.iter().map(|t| 10f64.powf(*t)).collect();
        if !usable(&lk) {
            // Still nothing usable (pathological θ): a constant model, certain nowhere.
            let mean = self.y.iter().sum::<f64>() / n as f64;
            return Ok(self.constant_model(mean, log10_theta, theta, guard));
        }
        // alpha = Ψ⁻¹(y − 1μ̂) = L⁻ᵀ (L⁻¹(y − 1μ̂)); ws.uy holds the inner factor.
        let chol = std::mem::take(&mut ws.psi);
        let mut alpha = ws.uy.clone();
        linalg::backward(&chol, n, &mut alpha);
        let reinterp = if cfg.reinterpolate {
            Some(reinterpolation(&self.dist, &theta, lambda, &alpha, &chol))
        } else {
            None
        };
        Ok(Kriging {
            types: self.types,
            n,
            k,
            x_min: self.x_min,
            x_range: self.x_range,
            cols: self.dist.cols,
            factor: self.dist.factor,
            log10_theta: log10_theta.to_vec(),
            theta,
            log10_lambda: if use_lambda { l10 } else { f64::NEG_INFINITY },
            lambda,
            mu: lk.mu,
            sigma2: lk.sigma2,
            neg_ln_like: lk.neg_ln_like,
            chol,
            alpha,
            reinterp,
            best_mean: self.best_mean,
            evaluations: 0,
            guard,
            incumbents: self.incumbents,
            searched: Vec::new(),
            full_search_rows: 0,
        })
    }

    fn constant_model(
        self,
        mean: f64,
        log10_theta: &[f64],
        theta: Vec<f64>,
        guard: Option<String>,
    ) -> Kriging {
        let n = self.n;
        let var = self.y.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64;
        let mut chol = vec![0.0; n * n];
        for i in 0..n {
            chol[i * n + i] = 1.0;
        }
        Kriging {
            types: self.types,
            n,
            k: self.k,
            x_min: self.x_min,
            x_range: self.x_range,
            cols: self.dist.cols,
            factor: self.dist.factor,
            log10_theta: log10_theta.to_vec(),
            theta: vec![0.0; theta.len()],
            log10_lambda: f64::NEG_INFINITY,
            lambda: 0.0,
            mu: mean,
            sigma2: var,
            neg_ln_like: 1e4,
            chol,
            alpha: vec![0.0; n],
            reinterp: None,
            best_mean: self.best_mean,
            evaluations: 0,
            guard: guard.map(|g| g + "; no λ helped, so the model is the constant mean"),
            incumbents: self.incumbents,
            searched: Vec::new(),
            full_search_rows: 0,
        }
    }
}

/// Forrester's re-interpolation parts (module docs), with SPOT's inverse fallbacks.
fn reinterpolation(
    dist: &Distances,
    theta: &[f64],
    lambda: f64,
    alpha: &[f64],
    chol: &[f64],
) -> Reinterpolation {
    let n = dist.n;
    let mut psi_b = vec![0.0; n * n];
    let mut colsum = vec![0.0; n];
    likelihood::build_psi(dist, theta, lambda, &mut psi_b, &mut colsum, true);
    for i in 0..n {
        psi_b[i * n + i] = (psi_b[i * n + i] - lambda) + f64::EPSILON;
    }
    let mut q = 0.0;
    for i in 0..n {
        q += alpha[i] * linalg::dot(&psi_b[i * n..i * n + n], alpha);
    }
    let sigma2 = q / n as f64;
    let m = nalgebra::DMatrix::from_row_slice(n, n, &psi_b);
    let inv = invert_like_r_solve(&m).or_else(|| {
        let tol = f64::EPSILON.sqrt();
        let svd = m.clone().svd(true, true);
        let smax = svd.singular_values.max();
        svd.pseudo_inverse(tol * smax).ok()
    });
    let psi_b_inv = match inv {
        // nalgebra is column-major; Ψ_B⁻¹ is symmetric up to round-off, store it row-major.
        Some(inv) => inv.transpose().as_slice().to_vec(),
        None => {
            let mut full = vec![0.0; n * n];
            for j in 0..n {
                let mut e = vec![0.0; n];
                e[j] = 1.0;
                linalg::chol_solve(chol, n, &mut e);
                for i in 0..n {
                    full[i * n + j] = e[i];
                }
            }
            full
        }
    };
    Reinterpolation { sigma2, psi_b_inv }
}

/// R's `solve(A)`: an LU inverse, refused (None) when A is singular or its estimated
/// reciprocal condition number is below machine epsilon.
fn invert_like_r_solve(m: &nalgebra::DMatrix<f64>) -> Option<nalgebra::DMatrix<f64>> {
    let n = m.nrows();
    let lu = m.clone().lu();
    if !lu.is_invertible() {
        return None;
    }
    let norm1 = (0..n)
        .map(|j| m.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let (mut x, mut xi, mut z) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let est = linalg::inv_norm1_estimate(
        n,
        &mut |b: &mut [f64]| {
            let mut v = nalgebra::DVector::from_column_slice(b);
            if lu.solve_mut(&mut v) {
                b.copy_from_slice(v.as_slice());
            } else {
                b.fill(f64::NAN);
            }
        },
        &mut x,
        &mut xi,
        &mut z,
    );
    let rcond = 1.0 / (norm1 * est);
    if rcond.is_nan() || rcond < f64::EPSILON {
        return None;
    }
    lu.try_inverse()
}

/// The rows of `x` grouped by equal point (+0.0 and −0.0 are the same point), in order of
/// first occurrence, each group its row indices in order: what Kriging's replicate grouping,
/// its best mean over distinct points and the GP's replicate grouping all read.
pub(crate) fn distinct_rows(x: &[Vec<f64>]) -> Vec<Vec<usize>> {
    use std::collections::HashMap;
    let mut index: HashMap<Vec<u64>, usize> = HashMap::new();
    let mut members: Vec<Vec<usize>> = Vec::new();
    for (i, p) in x.iter().enumerate() {
        let key: Vec<u64> = p.iter().map(|c| (c + 0.0).to_bits()).collect();
        let g = *index.entry(key).or_insert_with(|| {
            members.push(Vec::new());
            members.len() - 1
        });
        members[g].push(i);
    }
    members
}

/// The distinct rows of x (`members`, from [`distinct_rows`]), the mean of y at each and their
/// [`likelihood::Groups`]; `None` where no row repeats (the fit is then the ungrouped one).
#[allow(clippy::type_complexity)]
fn group_replicates(
    x: &[Vec<f64>],
    y: &[f64],
    members: &[Vec<usize>],
) -> Option<(Vec<Vec<f64>>, Vec<f64>, likelihood::Groups)> {
    if members.len() == x.len() {
        return None;
    }
    let mut gx = Vec::with_capacity(members.len());
    let mut gy = Vec::with_capacity(members.len());
    let mut g = likelihood::Groups {
        inv_reps: Vec::with_capacity(members.len()),
        total: y.len(),
        ss_within: 0.0,
        ln_reps: 0.0,
    };
    for m in members {
        let a = m.len() as f64;
        let mean = m.iter().map(|&i| y[i]).sum::<f64>() / a;
        g.ss_within += m
            .iter()
            .map(|&i| (y[i] - mean) * (y[i] - mean))
            .sum::<f64>();
        g.inv_reps.push(1.0 / a);
        g.ln_reps += a.ln();
        gx.push(x[m[0]].clone());
        gy.push(mean);
    }
    Some((gx, gy, g))
}

/// min over the distinct rows (`members`, from [`distinct_rows`]) of the mean of y at each
/// (SPOT's `fit$min`).
fn best_mean_over_unique(members: &[Vec<usize>], y: &[f64]) -> f64 {
    members
        .iter()
        .map(|m| m.iter().fold(0.0, |s, &i| s + y[i]) / m.len() as f64)
        .fold(f64::INFINITY, f64::min)
}

/// The surrogate a plan's `model.type` names, fitted: SPOT's [`Kriging`] or the [`gp::Gp`].
#[derive(Debug, Clone)]
pub enum Surrogate {
    Kriging(Kriging),
    Gp(gp::Gp),
}

impl Surrogate {
    /// The rows the second search starts around (both models keep the same ones).
    pub fn incumbents(&self) -> &[Vec<f64>] {
        match self {
            Surrogate::Kriging(m) => m.incumbents(),
            Surrogate::Gp(g) => g.incumbents(),
        }
    }

    /// Fits the plan's model from `warm`, the previous fit's [`WarmStart`], which it updates.
    /// Kriging draws its full likelihood search's random numbers from `rng` and starts a
    /// warm fit's local search from `warm` (`model.warm_fit`); the GP's MAP fit draws none
    /// and always starts from `warm`.
    pub fn fit<R: Rng + ?Sized>(
        plan: &Plan,
        x: &[Vec<f64>],
        y: &[f64],
        warm: &mut Option<WarmStart>,
        rng: &mut R,
    ) -> Result<Surrogate, FitError> {
        match plan.control.model.kind {
            crate::plan::ModelKind::Kriging => {
                let cfg = KrigingConfig::from_plan(plan);
                let m = Kriging::fit_warm(x, y, &cfg, rng, warm.as_ref())?;
                if cfg.warm_fit > 0.0 {
                    *warm = Some(m.warm_start());
                }
                Ok(Surrogate::Kriging(m))
            }
            crate::plan::ModelKind::Gp => {
                let g = Self::fit_gp(plan, x, y, warm.as_ref(), gp::MIN_NOISE)?;
                *warm = Some(WarmStart {
                    params: g.params().to_vec(),
                    full_search_rows: 0,
                });
                Ok(Surrogate::Gp(g))
            }
        }
    }

    /// The plan's GP with noise variance at least `jitter` (fixed at it without noise),
    /// started from `warm`'s parameters.
    pub fn fit_gp(
        plan: &Plan,
        x: &[Vec<f64>],
        y: &[f64],
        warm: Option<&WarmStart>,
        jitter: f64,
    ) -> Result<gp::Gp, FitError> {
        let (lower, upper) = plan.bounds();
        let cfg = gp::GpConfig {
            types: plan.types(),
            lower,
            upper,
            noise: plan.control.noise,
            jitter,
        };
        gp::Gp::fit(x, y, &cfg, warm.map(|w| &w.params[..]))
    }

    pub fn infill(&self, target: Target, x: &[f64]) -> f64 {
        match self {
            Surrogate::Kriging(m) => m.infill(target, x),
            Surrogate::Gp(m) => m.infill(target, x),
        }
    }

    pub fn infill_many(&self, target: Target, xs: &[Vec<f64>]) -> Vec<f64> {
        match self {
            Surrogate::Kriging(m) => m.infill_many(target, xs),
            Surrogate::Gp(m) => m.infill_many(target, xs),
        }
    }

    /// See [`Kriging::kernel_weights`].
    pub fn kernel_weights(&self) -> Vec<f64> {
        match self {
            Surrogate::Kriging(m) => m.kernel_weights(),
            Surrogate::Gp(m) => m.kernel_weights(),
        }
    }

    pub fn predict(&self, x: &[f64]) -> Prediction {
        match self {
            Surrogate::Kriging(m) => m.predict(x),
            Surrogate::Gp(m) => m.predict(x),
        }
    }
}

/// θ per unit of the input scale: a factor's θ as it is (its d is 0 or 1), a numeric one's
/// divided by the squared range the model scaled that input by. Both surrogates' escape zones
/// use it, so a zone is measured the same way whichever model set it.
pub(crate) fn kernel_weights(theta: &[f64], range: &[f64], types: &[VarType]) -> Vec<f64> {
    theta
        .iter()
        .zip(range)
        .enumerate()
        .map(|(l, (t, r))| {
            if types.get(l) == Some(&VarType::Factor) {
                *t
            } else {
                t / (r * r)
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// `points` distinct 2-D points, each evaluated `reps` times with noise of sd 0.5 (rows
    /// in the order the engine journals them: the design stacked, replicate by replicate).
    fn replicated(points: usize, reps: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let base: Vec<Vec<f64>> = (0..points)
            .map(|_| vec![rng.random::<f64>() * 15.0 - 5.0, rng.random::<f64>() * 15.0])
            .collect();
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for _ in 0..reps {
            for p in &base {
                x.push(p.clone());
                let noise = (rng.random::<f64>() - 0.5) * 0.5 * 12f64.sqrt();
                y.push(crate::objective::functions::branin(p[0], p[1]) + noise);
            }
        }
        (x, y)
    }

    fn cfg(group: bool) -> KrigingConfig {
        KrigingConfig {
            reinterpolate: false,
            budget_per_parameter: 40,
            group_replicates: group,
            ..KrigingConfig::spot(vec![VarType::Numeric; 2])
        }
    }

    fn warm_cfg(warm_fit: f64) -> KrigingConfig {
        KrigingConfig {
            warm_fit,
            ..cfg(false)
        }
    }

    /// A warm fit without a warm start, or with warm fits off, is the full DE search: the
    /// same model and the same draws from the random stream as `fit`.
    #[test]
    fn warm_fit_without_a_start_is_the_full_search() {
        let (x, y) = replicated(12, 1, 3);
        let mut r1 = ChaCha8Rng::seed_from_u64(4);
        let mut r2 = ChaCha8Rng::seed_from_u64(4);
        let a = Kriging::fit(&x, &y, &warm_cfg(0.0), &mut r1).expect("fits");
        let b = Kriging::fit_warm(&x, &y, &warm_cfg(0.2), &mut r2, None).expect("fits");
        assert_eq!(a.log10_theta(), b.log10_theta());
        assert_eq!(a.neg_ln_like().to_bits(), b.neg_ln_like().to_bits());
        assert_eq!(a.evaluations(), b.evaluations());
        assert_eq!(r1.random::<u64>(), r2.random::<u64>());
        let w = b.warm_start();
        assert_eq!(w.full_search_rows, 12);
        assert_eq!(&w.params[..2], b.log10_theta());
        assert_eq!(w.params[2], b.log10_lambda());
        // Off, a warm start is ignored: the full search again.
        let mut r3 = ChaCha8Rng::seed_from_u64(4);
        let c = Kriging::fit_warm(&x, &y, &warm_cfg(0.0), &mut r3, Some(&w)).expect("fits");
        assert_eq!(c.log10_theta(), a.log10_theta());
        assert_eq!(c.evaluations(), a.evaluations());
    }

    /// Within the growth allowance, the fit is a local search from the warm start: no random
    /// numbers drawn, at most its budget of likelihood evaluations, a likelihood never worse
    /// than the start's on the new data, and the last full search's row count carried on.
    /// Past it, or below [`WARM_FIT_MIN_ROWS`], the full search runs and restarts the count.
    #[test]
    fn warm_fit_searches_locally_until_the_rows_have_grown() {
        let m = WARM_FIT_MIN_ROWS;
        let (x, y) = replicated(m + 20, 1, 8);
        let cfg = warm_cfg(0.25);
        let first = Kriging::fit_warm(
            &x[..m],
            &y[..m],
            &cfg,
            &mut ChaCha8Rng::seed_from_u64(1),
            None,
        )
        .expect("fits");
        let w = first.warm_start();
        assert_eq!(w.full_search_rows, m);
        // m + 6 rows < 1.25 m: local.
        let rows = m + 6;
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let untouched = ChaCha8Rng::seed_from_u64(2).random::<u64>();
        let local =
            Kriging::fit_warm(&x[..rows], &y[..rows], &cfg, &mut rng, Some(&w)).expect("fits");
        assert_eq!(rng.random::<u64>(), untouched, "a local fit draws nothing");
        assert!(local.evaluations() <= WARM_FIT_BUDGET_PER_PARAMETER * 3 + 1);
        let at_start =
            Kriging::neg_ln_like_at(&x[..rows], &y[..rows], &cfg, &w.params).expect("ok");
        assert!(
            local.neg_ln_like() <= at_start,
            "{} > {at_start}",
            local.neg_ln_like()
        );
        assert_eq!(local.warm_start().full_search_rows, m);
        // 1.25 m rows (rounded up): the full search, as `fit` runs it.
        let grown = (m * 5).div_ceil(4);
        let full = Kriging::fit_warm(
            &x[..grown],
            &y[..grown],
            &cfg,
            &mut ChaCha8Rng::seed_from_u64(2),
            Some(&local.warm_start()),
        )
        .expect("fits");
        let plain = Kriging::fit(
            &x[..grown],
            &y[..grown],
            &cfg,
            &mut ChaCha8Rng::seed_from_u64(2),
        )
        .expect("fits");
        assert_eq!(full.log10_theta(), plain.log10_theta());
        assert_eq!(full.warm_start().full_search_rows, grown);
        // Too few rows, a start of another shape, or one outside the bounds: not used.
        let few = Kriging::fit_warm(
            &x[..m - 1],
            &y[..m - 1],
            &cfg,
            &mut ChaCha8Rng::seed_from_u64(3),
            Some(&w),
        )
        .expect("fits");
        assert_eq!(few.warm_start().full_search_rows, m - 1);
        let mut odd = w.clone();
        odd.params.push(0.0);
        let mut out = w.clone();
        out.params[0] = 50.0;
        for bad in [odd, out] {
            let r = Kriging::fit_warm(
                &x[..=m],
                &y[..=m],
                &cfg,
                &mut ChaCha8Rng::seed_from_u64(3),
                Some(&bad),
            )
            .expect("fits");
            assert_eq!(r.warm_start().full_search_rows, m + 1);
        }
    }

    /// Where no configuration repeats, grouping changes nothing: the same hyperparameters,
    /// the same predictions, bit for bit, from the same random stream.
    #[test]
    fn grouped_fit_without_replicates_is_the_ungrouped_fit() {
        let (x, y) = replicated(14, 1, 5);
        let fit = |group| {
            let mut rng = ChaCha8Rng::seed_from_u64(9);
            Kriging::fit(&x, &y, &cfg(group), &mut rng).expect("fits")
        };
        let (a, b) = (fit(false), fit(true));
        assert_eq!(a.len(), 14);
        assert_eq!(b.len(), 14);
        assert_eq!(a.log10_theta(), b.log10_theta());
        assert_eq!(a.lambda().to_bits(), b.lambda().to_bits());
        assert_eq!(a.neg_ln_like().to_bits(), b.neg_ln_like().to_bits());
        for p in [[0.0, 2.0], [9.0, 14.0], [-4.5, 7.5]] {
            assert_eq!(a.predict(&p), b.predict(&p));
        }
    }

    /// With replicates, the grouped likelihood is the likelihood of every evaluation, and the
    /// grouped model predicts what the model on all rows predicts, at the same
    /// hyperparameters (up to rounding), while fitting one row per configuration.
    #[test]
    fn grouped_likelihood_and_predictions_are_those_of_every_row() {
        let (x, y) = replicated(10, 3, 7);
        // Two configurations get an extra replicate: the counts differ between rows.
        let (mut x, mut y) = (x, y);
        x.push(x[0].clone());
        y.push(y[0] + 0.3);
        x.push(x[4].clone());
        y.push(y[4] - 0.2);
        for params in [[-1.0, 0.5, -2.0], [0.3, -0.7, -4.0], [-2.0, -2.0, -1.0]] {
            let full = Kriging::neg_ln_like_at(&x, &y, &cfg(false), &params).expect("full");
            let grouped = Kriging::neg_ln_like_at(&x, &y, &cfg(true), &params).expect("grouped");
            assert!(
                (full - grouped).abs() <= 1e-8 * full.abs().max(1.0),
                "{params:?}: {full} vs {grouped}"
            );
            let a = Kriging::with_hyperparameters(&x, &y, &cfg(false), &params[..2], params[2])
                .expect("full");
            let b = Kriging::with_hyperparameters(&x, &y, &cfg(true), &params[..2], params[2])
                .expect("grouped");
            assert_eq!((a.len(), b.len()), (32, 10));
            assert!(a.guard().is_none() && b.guard().is_none());
            assert!((a.sigma2() - b.sigma2()).abs() <= 1e-9 * a.sigma2());
            assert!((a.mu() - b.mu()).abs() <= 1e-9 * a.mu().abs().max(1.0));
            assert_eq!(a.best_mean(), b.best_mean());
            assert_eq!(a.incumbents(), b.incumbents());
            for p in [x[0].clone(), x[3].clone(), vec![2.5, 2.5], vec![-5.0, 15.0]] {
                let (pa, pb) = (a.predict(&p), b.predict(&p));
                assert!((pa.mean - pb.mean).abs() <= 1e-7 * pa.mean.abs().max(1.0));
                assert!(
                    (pa.sd - pb.sd).abs() <= 1e-6 * pa.sd.max(1e-3),
                    "{pa:?} vs {pb:?}"
                );
            }
        }
    }

    /// Predictions in a batch, two at a time with one pass over the factor, are the single
    /// predictions to the bit: an odd batch (the last point alone), a batch large enough to
    /// run in parallel, and a reinterpolating model (whose variance takes no sweep).
    #[test]
    fn batched_predictions_are_the_single_ones() {
        let (x, y) = replicated(40, 1, 11);
        for reinterpolate in [false, true] {
            let mut c = cfg(false);
            c.reinterpolate = reinterpolate;
            let m = Kriging::with_hyperparameters(&x, &y, &c, &[-0.7, 0.4], -3.0).expect("fits");
            for count in [1usize, 7, 2_600] {
                let probes: Vec<Vec<f64>> = (0..count)
                    .map(|i| {
                        let t = i as f64;
                        vec![-5.0 + (t * 0.37) % 15.0, (t * 0.61) % 15.0]
                    })
                    .collect();
                let many = m.predict_many(&probes);
                assert_eq!(many.len(), count);
                for (p, got) in probes.iter().zip(&many) {
                    let want = m.predict(p);
                    assert_eq!(got.mean.to_bits(), want.mean.to_bits(), "{p:?}");
                    assert_eq!(got.sd.to_bits(), want.sd.to_bits(), "{p:?}");
                }
            }
        }
    }

    /// Grouping needs the nugget: without it every evaluation stays a row (SPOT's fit).
    #[test]
    fn grouping_without_the_nugget_fits_every_row() {
        let (x, y) = replicated(8, 2, 3);
        let mut c = cfg(true);
        c.use_lambda = false;
        let m = Kriging::with_hyperparameters(&x, &y, &c, &[-1.0, -1.0], 0.0).expect("fits");
        assert_eq!(m.len(), 16);
    }
}
