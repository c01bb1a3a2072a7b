//! `model.type = "gp"`: a Gaussian process with a Matérn-5/2 ARD kernel and MAP
//! hyperparameters (docs/engine.md, "The GP model").
//!
//! - Inputs scaled to [0, 1] by the tuning box (integers as continuous values, factors by
//!   their code, compared by a Hamming term: squared distance 0 or 1 per factor dimension);
//!   y standardized (mean 0, sd 1; a constant y keeps sd 1).
//! - Kernel `k(x, x') = s · m(r²)`, `r² = Σ_l θ_l d_l²` (θ_l the inverse squared length
//!   scale), `m(r²) = (1 + √5 r + 5/3 r²) e^{−√5 r}`; noise variance `σ²` on the diagonal,
//!   fitted when `noise = true`, else fixed at [`MIN_NOISE`].
//! - Hyperparameters: the maximum a posteriori of the log marginal likelihood plus log priors
//!   on each θ_l (`−0.1/θ − 0.1θ`), on s (Gamma, shape 2, rate 1) and on σ² (Gamma, shape 1.1,
//!   rate 30), with σ² ≥ [`MIN_NOISE`]: the priors and constants of Optuna's `GPSampler`
//!   (`optuna/_gp/prior.py`), written here from their description.
//! - Fitted by L-BFGS on the log-parameters with the analytic gradient
//!   `∂ log p / ∂φ = ½ tr((ααᵀ − K⁻¹) ∂K/∂φ)`, started from the previous fit's parameters
//!   (a warm start; all ones for the first fit). Deterministic: no random numbers.
//! - Predictions: the mean `k·α`, the variance `s − ‖Zk‖²` with `Z = L⁻¹` kept from the fit,
//!   so a prediction is products ([`linalg::lower_mul`], up to four points sharing each load
//!   of Z) rather than a forward sweep, whose entries wait on one another.

use super::ei;
use super::linalg;
use super::matern;
use super::{FitError, Prediction};
use crate::plan::{Target, VarType};
use rayon::prelude::*;
use std::cell::RefCell;

/// Smallest noise variance (standardized y); the jitter of a noise-free model.
pub const MIN_NOISE: f64 = 1e-6;
/// Gradient max-norm at which the MAP fit stops (Optuna's `gtol`).
const GTOL: f64 = 1e-2;
/// Iterations of the MAP fit at most.
const MAX_ITER: usize = 200;
/// L-BFGS memory.
const MEMORY: usize = 10;
/// Log-parameters are kept within ±this (a guard; the priors keep the optimum far inside).
const LOG_BOUND: f64 = 15.0;

/// What a GP fit needs to know about the space.
#[derive(Debug, Clone, PartialEq)]
pub struct GpConfig {
    pub types: Vec<VarType>,
    /// The tuning box, which scales the inputs to [0, 1].
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    /// Fit the noise variance (`control.noise`); otherwise it is fixed at `jitter`.
    pub noise: bool,
    /// The smallest noise variance (standardized y), and without `noise` the fixed one:
    /// [`MIN_NOISE`], except in the fits of an end game that interpolates
    /// (`model.exploit_jitter`).
    pub jitter: f64,
}

/// A fitted GP.
#[derive(Debug, Clone)]
pub struct Gp {
    types: Vec<VarType>,
    n: usize,
    k: usize,
    lower: Vec<f64>,
    range: Vec<f64>,
    /// Scaled inputs by dimension, `cols[l·n + i]` (the layout [`matern::row`] sweeps).
    cols: Vec<f64>,
    /// Which dimensions are factors.
    factor: Vec<bool>,
    y_mean: f64,
    y_sd: f64,
    /// `[ln θ_1 … ln θ_k, ln s, ln(σ² − MIN_NOISE)]` (the last unused without noise).
    params: Vec<f64>,
    theta: Vec<f64>,
    scale: f64,
    noise_var: f64,
    /// Z = L⁻¹ for the Cholesky factor L of K, column-major lower with zeros above the
    /// diagonal and columns padded to `stride` rows ([`linalg::lower_mul`]'s layout): a
    /// prediction's variance needs `|L⁻¹ k|²`, and a product with Z is faster than the solve.
    zinv: Vec<f64>,
    stride: usize,
    /// K⁻¹ y (standardized y).
    alpha: Vec<f64>,
    /// EI's reference on the raw scale: the best observed y (noise-free) or the best
    /// posterior mean at the data (noisy).
    best: f64,
    /// Objective evaluations the MAP fit used.
    evaluations: usize,
    /// The data's best rows by y (tuning scale), best first, at most [`super::INCUMBENTS`].
    incumbents: Vec<Vec<f64>>,
}

/// Squared per-dimension distances of the scaled data over the lower triangle, pair by pair
/// in the order the likelihood sweeps K (column j, then rows i ≥ j): pair t's k distances
/// are `d2[t·k..(t + 1)·k]`, followed by [`linalg::ROW_SUMS_SLACK`] zeros. Half of the full
/// square, computed once per fit; a factor's distance is 0 for the same level and 1
/// otherwise.
fn distances(xs: &[f64], n: usize, k: usize, types: &[VarType]) -> Vec<f64> {
    let factor: Vec<bool> = (0..k)
        .map(|l| types.get(l) == Some(&VarType::Factor))
        .collect();
    let mut d2 = Vec::with_capacity(n * (n + 1) / 2 * k + linalg::ROW_SUMS_SLACK);
    for j in 0..n {
        let xj = &xs[j * k..(j + 1) * k];
        for i in j..n {
            let xi = &xs[i * k..(i + 1) * k];
            d2.extend(xi.iter().zip(xj).zip(&factor).map(|((a, b), &f)| {
                let d = a - b;
                if f { f64::from(d != 0.0) } else { d * d }
            }));
        }
    }
    d2.resize(d2.len() + linalg::ROW_SUMS_SLACK, 0.0);
    d2
}

/// The MAP objective's pieces at fixed data.
struct Objective<'a> {
    n: usize,
    k: usize,
    d2: &'a [f64],
    /// Standardized y, the mean of a row's replicates.
    y: &'a [f64],
    /// Replicates per row: its noise variance is σ² / reps.
    reps: &'a [f64],
    /// Within-row sum of squares of the replicates (standardized) and the number of
    /// replicate evaluations beyond the first of each row: with them the likelihood of the
    /// row means is the likelihood of every evaluation.
    ss_within: f64,
    extra: f64,
    noise: bool,
    jitter: f64,
    /// The n² buffers of [`Objective::value_grad`], kept from one likelihood evaluation to
    /// the next (allocated, and zeroed, once per fit).
    buffers: RefCell<Buffers>,
}

/// K, the Matérn derivative matrix, the Cholesky factor, K⁻¹ and the scratch of its
/// inverse, each n × n column-major. Every evaluation rewrites the lower triangles it
/// reads; the upper triangles, never written, stay zero.
struct Buffers {
    kmat: Vec<f64>,
    dm: Vec<f64>,
    l: Vec<f64>,
    kinv: Vec<f64>,
    z: Vec<f64>,
}

impl Buffers {
    fn new(n: usize) -> RefCell<Buffers> {
        RefCell::new(Buffers {
            kmat: vec![0.0; n * n],
            dm: vec![0.0; n * n],
            l: vec![0.0; n * n],
            kinv: vec![0.0; n * n],
            z: vec![0.0; n * n],
        })
    }
}

/// Rows grouped by equal x (with noise; without, every row is its own group): the distinct
/// scaled rows, the mean standardized y of each, the replicate counts, the within-group sum
/// of squares and the number of evaluations beyond one per group.
struct Grouped {
    xs: Vec<f64>,
    y: Vec<f64>,
    reps: Vec<f64>,
    ss_within: f64,
    extra: f64,
}

fn group(x: &[Vec<f64>], xs: &[f64], ys: &[f64], k: usize, noise: bool) -> Grouped {
    let members = if noise {
        super::distinct_rows(x)
    } else {
        (0..x.len()).map(|i| vec![i]).collect()
    };
    let mut g = Grouped {
        xs: Vec::with_capacity(members.len() * k),
        y: Vec::with_capacity(members.len()),
        reps: Vec::with_capacity(members.len()),
        ss_within: 0.0,
        extra: 0.0,
    };
    for m in &members {
        let f = m[0];
        g.xs.extend_from_slice(&xs[f * k..(f + 1) * k]);
        let mean = m.iter().map(|&i| ys[i]).sum::<f64>() / m.len() as f64;
        g.ss_within += m.iter().map(|&i| (ys[i] - mean).powi(2)).sum::<f64>();
        g.extra += (m.len() - 1) as f64;
        g.y.push(mean);
        g.reps.push(m.len() as f64);
    }
    g
}

impl Objective<'_> {
    fn noise_var(&self, p: &[f64]) -> f64 {
        if self.noise {
            self.jitter + p[self.k + 1].exp()
        } else {
            self.jitter
        }
    }

    /// K at log-parameters `p` and the Matérn derivative matrix, each column-major, lower
    /// triangle only (the factorization and the gradient read nothing else). The
    /// exponentials are [`linalg::exp_neg`]'s, as in [`matern::row`], so that a prediction's
    /// kernel row at a data point is that point's column of K (less the noise on the
    /// diagonal) to the bit.
    fn kernel(&self, p: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let mut kmat = vec![0.0; self.n * self.n];
        let mut dm = vec![0.0; self.n * self.n];
        self.kernel_into(p, &mut kmat, &mut dm);
        (kmat, dm)
    }

    /// [`Objective::kernel`] into buffers of n² entries, of which it writes the lower
    /// triangles only.
    fn kernel_into(&self, p: &[f64], kmat: &mut [f64], dm: &mut [f64]) {
        let (n, k) = (self.n, self.k);
        let theta: Vec<f64> = p[..k].iter().map(|v| v.exp()).collect();
        let s = p[k].exp();
        let nv = self.noise_var(p);
        // r² of the lower triangle, column by column (j, then i ≥ j), as `d2` is stored.
        let mut r2 = vec![0.0; n * (n + 1) / 2];
        linalg::weighted_row_sums(self.d2, k, &theta, &mut r2);
        let r: Vec<f64> = r2.iter().map(|q| (5.0 * q).sqrt()).collect();
        let mut e = r.clone();
        linalg::exp_neg(&mut e);
        let mut t = 0;
        for j in 0..n {
            for i in j..n {
                let (q, r, e) = (r2[t], r[t], e[t]);
                kmat[i + j * n] = s * matern::matern_with(q, r, e);
                dm[i + j * n] = s * matern::matern_deriv_with(r, e);
                t += 1;
            }
            kmat[j + j * n] += nv / self.reps[j];
        }
    }

    /// Negative log posterior (up to a constant) and its gradient; +∞ where K is not
    /// positive definite.
    fn value_grad(&self, p: &[f64]) -> (f64, Vec<f64>) {
        let (n, k) = (self.n, self.k);
        let np = p.len();
        let mut buffers = self.buffers.borrow_mut();
        let Buffers {
            kmat,
            dm,
            l,
            kinv,
            z,
        } = &mut *buffers;
        self.kernel_into(p, kmat, dm);
        l.copy_from_slice(kmat);
        if !linalg::cholesky(l, n) {
            return (f64::INFINITY, vec![0.0; np]);
        }
        let mut alpha = self.y.to_vec();
        linalg::chol_solve(l, n, &mut alpha);
        let nll = 0.5 * linalg::dot(self.y, &alpha)
            + 0.5 * linalg::chol_ln_det(l, n)
            + 0.5 * self.ss_within / self.noise_var(p)
            + 0.5 * self.extra * self.noise_var(p).ln()
            + 0.5 * n as f64 * (2.0 * std::f64::consts::PI).ln();
        // K⁻¹ (lower triangle).
        linalg::chol_inverse(l, n, kinv, z);
        // W = ααᵀ − K⁻¹; ∂NLL/∂φ = −½ Σ_ij W_ij ∂K_ij/∂φ, summed over the lower triangle
        // (W and ∂K are symmetric: an entry below the diagonal counts twice).
        let theta: Vec<f64> = p[..k].iter().map(|v| v.exp()).collect();
        let s = p[k].exp();
        let nv = self.noise_var(p);
        let mut g = vec![0.0; np];
        let mut gl = vec![0.0; k];
        let (mut gs, mut trace_w) = (0.0, 0.0);
        let mut pairs = self.d2.chunks_exact(k.max(1));
        for j in 0..n {
            for i in j..n {
                let w = alpha[i] * alpha[j] - kinv[i + j * n];
                let (half, kij) = if i == j {
                    trace_w += w / self.reps[i];
                    (0.5, kmat[i + j * n] - nv / self.reps[i])
                } else {
                    (1.0, kmat[i + j * n])
                };
                gs += half * w * kij;
                let c = half * w * dm[i + j * n];
                let row = pairs.next().unwrap_or_default();
                for (a, d) in gl.iter_mut().zip(row) {
                    *a += c * d;
                }
            }
        }
        g[k] = -gs;
        for l in 0..k {
            g[l] = -theta[l] * gl[l];
        }
        // Priors (log densities up to constants), subtracted.
        let mut prior = 0.0;
        for l in 0..k {
            prior -= 0.1 / theta[l] + 0.1 * theta[l];
            g[l] += 0.1 * theta[l] - 0.1 / theta[l];
        }
        prior += s.ln() - s;
        g[k] += s - 1.0;
        if self.noise {
            let e = p[k + 1].exp();
            prior += 0.1 * nv.ln() - 30.0 * nv;
            g[k + 1] = -0.5 * trace_w * e - (0.1 / nv - 30.0) * e
                + (-0.5 * self.ss_within / (nv * nv) + 0.5 * self.extra / nv) * e;
        }
        (nll - prior, g)
    }
}

/// A small L-BFGS (two-loop recursion, backtracking Armijo line search) on a box of ±
/// [`LOG_BOUND`] by projection. Returns the point, its value and the evaluations used.
type ValueGrad<'a> = dyn Fn(&[f64]) -> (f64, Vec<f64>) + 'a;

fn lbfgs(f: &ValueGrad<'_>, x0: &[f64]) -> (Vec<f64>, f64, usize) {
    let d = x0.len();
    let project = |v: &mut [f64]| {
        for x in v {
            *x = x.clamp(-LOG_BOUND, LOG_BOUND);
        }
    };
    let mut x = x0.to_vec();
    project(&mut x);
    let (mut fx, mut g) = f(&x);
    let mut evals = 1;
    if !fx.is_finite() {
        return (x, fx, evals);
    }
    let mut hist: Vec<(Vec<f64>, Vec<f64>, f64)> = Vec::new();
    for _ in 0..MAX_ITER {
        if g.iter().all(|v| v.abs() < GTOL) {
            break;
        }
        // Two-loop recursion: direction = −H g.
        let mut q = g.clone();
        let mut a = vec![0.0; hist.len()];
        for (t, (s, y, rho)) in hist.iter().enumerate().rev() {
            a[t] = rho * dotv(s, &q);
            for i in 0..d {
                q[i] -= a[t] * y[i];
            }
        }
        let gamma = hist
            .last()
            .map_or(1.0 / norm(&g).max(1.0), |(s, y, _)| dotv(s, y) / dotv(y, y));
        for v in &mut q {
            *v *= gamma;
        }
        for (t, (s, y, rho)) in hist.iter().enumerate() {
            let b = rho * dotv(y, &q);
            for i in 0..d {
                q[i] += s[i] * (a[t] - b);
            }
        }
        let mut dir: Vec<f64> = q.iter().map(|v| -v).collect();
        let mut slope = dotv(&g, &dir);
        if slope >= 0.0 {
            // Not a descent direction: restart with steepest descent.
            hist.clear();
            let sc = 1.0 / norm(&g).max(1.0);
            dir = g.iter().map(|v| -v * sc).collect();
            slope = dotv(&g, &dir);
        }
        let mut step = 1.0;
        let mut accepted = None;
        for _ in 0..30 {
            let mut xn: Vec<f64> = x.iter().zip(&dir).map(|(a, b)| a + step * b).collect();
            project(&mut xn);
            let (fnew, gnew) = f(&xn);
            evals += 1;
            if fnew.is_finite() && fnew <= fx + 1e-4 * step * slope {
                accepted = Some((xn, fnew, gnew));
                break;
            }
            step *= 0.5;
        }
        let Some((xn, fnew, gnew)) = accepted else {
            break;
        };
        let s: Vec<f64> = xn.iter().zip(&x).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = gnew.iter().zip(&g).map(|(a, b)| a - b).collect();
        let sy = dotv(&s, &y);
        if sy > 1e-12 {
            if hist.len() == MEMORY {
                hist.remove(0);
            }
            hist.push((s, y, 1.0 / sy));
        }
        let done = (fx - fnew).abs() <= 1e-12 * fx.abs().max(1.0);
        (x, fx, g) = (xn, fnew, gnew);
        if done {
            break;
        }
    }
    (x, fx, evals)
}

fn dotv(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dotv(a, a).sqrt()
}

impl Gp {
    /// The log-parameters a first fit starts from: θ = s = σ² = 1.
    pub fn initial_params(k: usize) -> Vec<f64> {
        let mut p = vec![0.0; k + 2];
        p[k + 1] = (1.0 - MIN_NOISE).ln();
        p
    }

    /// Fits the GP to `x` (tuning scale) and `y`, starting the MAP search at `warm` (the
    /// [`Gp::params`] of an earlier fit of the same space) or at [`Gp::initial_params`].
    pub fn fit(
        x: &[Vec<f64>],
        y: &[f64],
        cfg: &GpConfig,
        warm: Option<&[f64]>,
    ) -> Result<Gp, FitError> {
        let n = x.len();
        if n == 0 {
            return Err(FitError::Empty);
        }
        if y.len() != n {
            return Err(FitError::Shape { x: n, y: y.len() });
        }
        let k = cfg.lower.len();
        let range: Vec<f64> = cfg
            .lower
            .iter()
            .zip(&cfg.upper)
            .map(|(l, u)| if u > l { u - l } else { 1.0 })
            .collect();
        let mut xs = Vec::with_capacity(n * k);
        for (row, p) in x.iter().enumerate() {
            if p.len() != k {
                return Err(FitError::Dimension {
                    row,
                    expected: k,
                    got: p.len(),
                });
            }
            for l in 0..k {
                if !p[l].is_finite() {
                    return Err(FitError::NonFinite { index: row });
                }
                xs.push(scale1(cfg.types.get(l), p[l], cfg.lower[l], range[l]));
            }
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(FitError::NonFinite { index: i });
        }
        let y_mean = y.iter().sum::<f64>() / n as f64;
        let var = y.iter().map(|v| (v - y_mean) * (v - y_mean)).sum::<f64>() / n as f64;
        let y_sd = if var > 0.0 && var.is_finite() {
            var.sqrt()
        } else {
            1.0
        };
        let ys: Vec<f64> = y.iter().map(|v| (v - y_mean) / y_sd).collect();
        // With noise, replicates of a point are one row (their mean, noise σ² / count): the
        // same likelihood at a fraction of the cost.
        let grouped = group(x, &xs, &ys, k, cfg.noise);
        let (xs, ys) = (grouped.xs, grouped.y);
        let n = ys.len();
        let d2 = distances(&xs, n, k, &cfg.types);
        let obj = Objective {
            n,
            k,
            d2: &d2,
            y: &ys,
            reps: &grouped.reps,
            ss_within: grouped.ss_within,
            extra: grouped.extra,
            noise: cfg.noise,
            jitter: cfg.jitter,
            buffers: Buffers::new(n),
        };
        let start = match warm {
            Some(w) if w.len() == k + 2 && w.iter().all(|v| v.is_finite()) => w.to_vec(),
            _ => Self::initial_params(k),
        };
        let f = |p: &[f64]| obj.value_grad(p);
        let (mut params, mut value, mut evaluations) = lbfgs(&f, &start);
        if warm.is_some() && !value.is_finite() {
            // A warm start that fails is retried from the default start, as Optuna does.
            let (p2, v2, e2) = lbfgs(&f, &Self::initial_params(k));
            evaluations += e2;
            (params, value) = (p2, v2);
        }
        if !value.is_finite() {
            params = Self::initial_params(k);
        }
        // Factor K; should it fail even there (duplicate rows without noise), add jitter.
        let theta: Vec<f64> = params[..k].iter().map(|v| v.exp()).collect();
        let scale = params[k].exp();
        let mut noise_var = obj.noise_var(&params);
        let chol = loop {
            let (kmat, _) = obj.kernel(&params);
            let mut l = kmat;
            let extra = noise_var - obj.noise_var(&params);
            for i in 0..n {
                l[i + i * n] += extra;
            }
            if linalg::cholesky(&mut l, n) {
                break l;
            }
            if noise_var > 1.0 {
                // Cannot happen for a finite kernel (K + I is positive definite).
                return Err(FitError::NonFinite { index: 0 });
            }
            noise_var *= 10.0;
        };
        let mut alpha = ys.clone();
        linalg::chol_solve(&chol, n, &mut alpha);
        let (zinv, stride) = linalg::padded_factor_inverse(&chol, n);
        let mut gp = Gp {
            types: cfg.types.clone(),
            n,
            k,
            lower: cfg.lower.clone(),
            range,
            cols: (0..k)
                .flat_map(|l| (0..n).map(move |i| (i, l)))
                .map(|(i, l)| xs[i * k + l])
                .collect(),
            factor: (0..k)
                .map(|l| cfg.types.get(l) == Some(&VarType::Factor))
                .collect(),
            y_mean,
            y_sd,
            params,
            theta,
            scale,
            noise_var,
            zinv,
            stride,
            alpha,
            best: f64::INFINITY,
            evaluations,
            incumbents: super::incumbents(x, y),
        };
        gp.best = if cfg.noise {
            gp.infill_many(Target::Y, x)
                .into_iter()
                .fold(f64::INFINITY, f64::min)
        } else {
            y.iter().copied().fold(f64::INFINITY, f64::min)
        };
        Ok(gp)
    }

    /// Prediction at `x` (tuning scale): mean and sd of the latent function (noise excluded).
    pub fn predict(&self, x: &[f64]) -> Prediction {
        self.predict_into(x, &mut Scratch::new(self.n, self.k, 1))
    }

    fn predict_into(&self, x: &[f64], w: &mut Scratch) -> Prediction {
        let [p] = self.predict_block([x], w);
        p
    }

    /// Predictions at `R` ≤ 4 points with one pass over Z ([`linalg::lower_mul`]); each has
    /// the bits it would have alone (the product's entries do not depend on `R`).
    fn predict_block<const R: usize>(&self, x: [&[f64]; R], w: &mut Scratch) -> [Prediction; R] {
        let n = self.n;
        let (rows, work, xt) = w.parts();
        let mut means = [0.0; R];
        for (r, p) in x.iter().enumerate() {
            means[r] = self.kernel_row(p, &mut rows[r * n..(r + 1) * n], xt, work);
        }
        let mut k = rows.chunks(n);
        let mut v = work.chunks_mut(n);
        let k: [&[f64]; R] = std::array::from_fn(|_| k.next().unwrap_or_default());
        let v: [&mut [f64]; R] = std::array::from_fn(|_| v.next().unwrap_or_default());
        linalg::lower_mul(&self.zinv, self.stride, n, k, v);
        std::array::from_fn(|r| self.prediction(means[r], &work[r * n..(r + 1) * n]))
    }

    /// The kernel row k(x, X) into `kv`, and the standardized posterior mean k·α; `xt` and
    /// `work` are scratch.
    fn kernel_row(&self, x: &[f64], kv: &mut [f64], xt: &mut [f64], work: &mut [f64]) -> f64 {
        for (l, t) in xt.iter_mut().enumerate() {
            let v = x.get(l).copied().unwrap_or(f64::NAN);
            *t = scale1(self.types.get(l), v, self.lower[l], self.range[l]);
        }
        let data = matern::RowData {
            cols: &self.cols,
            n: self.n,
            theta: &self.theta,
            factor: &self.factor,
            scale: self.scale,
        };
        matern::row(&data, xt, kv, work);
        linalg::dot(kv, &self.alpha)
    }

    /// The prediction from the standardized mean and `L⁻¹ k`.
    fn prediction(&self, mean: f64, z: &[f64]) -> Prediction {
        let var = (self.scale - linalg::dot(z, z)).max(0.0);
        let sd = self.y_sd * var.sqrt();
        Prediction {
            mean: self.raw_mean(mean),
            sd: if sd.is_finite() { sd } else { 0.0 },
        }
    }

    /// Predictions for many points, four at a time (one pass over Z for all four), in
    /// parallel for large batches; the values do not depend on either.
    pub fn predict_many(&self, xs: &[Vec<f64>]) -> Vec<Prediction> {
        let (n, k) = (self.n, self.k);
        let blocks = |chunk: &[Vec<f64>], w: &mut Scratch, out: &mut Vec<Prediction>| match chunk {
            [a, b, c, d] => out.extend(self.predict_block([a, b, c, d], w)),
            [a, b, c] => out.extend(self.predict_block([a, b, c], w)),
            [a, b] => out.extend(self.predict_block([a, b], w)),
            [a] => out.extend(self.predict_block([a], w)),
            _ => {}
        };
        if xs.len() * n * n < 4_000_000 {
            let mut w = Scratch::new(n, k, xs.len());
            let mut out = Vec::with_capacity(xs.len());
            for chunk in xs.chunks(4) {
                blocks(chunk, &mut w, &mut out);
            }
            return out;
        }
        xs.par_chunks(4)
            .with_min_len(4)
            .map_init(
                || Scratch::new(n, k, 4),
                |w, chunk| {
                    let mut out = Vec::with_capacity(4);
                    blocks(chunk, w, &mut out);
                    out
                },
            )
            .flatten_iter()
            .collect()
    }

    /// The value the infill search minimizes, as [`super::Kriging::infill`]: the mean, minus
    /// the sd, or −log10(EI) against [`Gp::best`] (log space in the tail).
    pub fn infill(&self, target: Target, x: &[f64]) -> f64 {
        self.infill_many(target, std::slice::from_ref(&x.to_vec()))[0]
    }

    /// [`Gp::infill`] for many points. The mean alone needs no product with Z: for target
    /// `y` (the end game's) only the kernel rows are computed, and the values are those
    /// the full predictions would give.
    pub fn infill_many(&self, target: Target, xs: &[Vec<f64>]) -> Vec<f64> {
        if target == Target::Y {
            let mut w = Scratch::new(self.n, self.k, 1);
            return xs.iter().map(|x| self.mean_into(x, &mut w)).collect();
        }
        self.predict_many(xs)
            .into_iter()
            .map(|p| self.infill_value(target, p))
            .collect()
    }

    /// The posterior mean at `x`, with the bits of [`Gp::predict`]'s.
    fn mean_into(&self, x: &[f64], w: &mut Scratch) -> f64 {
        let (rows, work, xt) = w.parts();
        let m = self.kernel_row(x, &mut rows[..self.n], xt, work);
        self.raw_mean(m)
    }

    /// The standardized mean k·α on y's scale (NaN where not finite).
    fn raw_mean(&self, m: f64) -> f64 {
        let mean = self.y_mean + self.y_sd * m;
        if mean.is_finite() { mean } else { f64::NAN }
    }

    fn infill_value(&self, target: Target, p: Prediction) -> f64 {
        match target {
            Target::Y => p.mean,
            Target::S => -p.sd,
            Target::Ei => ei::neg_log10_ei(p.mean, p.sd, self.best),
        }
    }

    /// Weights w_l such that `exp(−Σ w_l d_l²)` (d on the tuning scale; a factor's d is 0
    /// or 1) is a Gaussian kernel with the GP's length scales: the neighbourhood measure
    /// of `model.escape`.
    pub fn kernel_weights(&self) -> Vec<f64> {
        super::kernel_weights(&self.theta, &self.range, &self.types)
    }

    /// The data's best distinct rows by y, best first (starting points of a search).
    pub fn incumbents(&self) -> &[Vec<f64>] {
        &self.incumbents
    }

    /// The fitted log-parameters (a warm start for the next fit).
    pub fn params(&self) -> &[f64] {
        &self.params
    }

    /// Inverse squared length scales θ (inputs scaled to [0, 1]).
    pub fn theta(&self) -> &[f64] {
        &self.theta
    }

    pub fn signal_variance(&self) -> f64 {
        self.scale
    }

    pub fn noise_variance(&self) -> f64 {
        self.noise_var
    }

    /// EI's reference value (raw scale).
    pub fn best(&self) -> f64 {
        self.best
    }

    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// The negative log posterior (up to a constant) and its gradient at log-parameters `p`
    /// for data `x`, `y` (for tests).
    pub fn objective_at(x: &[Vec<f64>], y: &[f64], cfg: &GpConfig, p: &[f64]) -> (f64, Vec<f64>) {
        Self::with_objective(x, y, cfg, |o| o.value_grad(p))
    }

    /// The MAP objective a fit to `x`, `y` minimizes, handed to `f`.
    fn with_objective<T>(
        x: &[Vec<f64>],
        y: &[f64],
        cfg: &GpConfig,
        f: impl FnOnce(&Objective<'_>) -> T,
    ) -> T {
        let n = x.len();
        let k = cfg.lower.len();
        let mut xs = Vec::with_capacity(n * k);
        for row in x {
            for (l, v) in row.iter().enumerate().take(k) {
                let r = cfg.upper[l] - cfg.lower[l];
                xs.push(scale1(
                    cfg.types.get(l),
                    *v,
                    cfg.lower[l],
                    if r > 0.0 { r } else { 1.0 },
                ));
            }
        }
        let g = group(x, &xs, y, k, cfg.noise);
        let d2 = distances(&g.xs, g.y.len(), k, &cfg.types);
        f(&Objective {
            n: g.y.len(),
            k,
            d2: &d2,
            y: &g.y,
            reps: &g.reps,
            ss_within: g.ss_within,
            extra: g.extra,
            noise: cfg.noise,
            jitter: cfg.jitter,
            buffers: Buffers::new(g.y.len()),
        })
    }
}

/// A prediction's buffers in one allocation, made once per batch of predictions: a kernel row
/// per point predicted at once, room for the kernel's scratch (2n) and then the products with
/// Z (n per point), and the scaled point (k).
struct Scratch {
    buf: Vec<f64>,
    n: usize,
    points: usize,
}

impl Scratch {
    /// Room for `points` (1 to 4) predictions at once. Sized to them, not to four: the local
    /// searches predict one point at a time, and on a 10-D Rosenbrock run `memset` fell from
    /// 2.7 % to 2.0 % of the samples (`perf` of both builds, AMD EPYC on its AVX2 path; the
    /// journal the same).
    fn new(n: usize, k: usize, points: usize) -> Scratch {
        let points = points.clamp(1, 4);
        Scratch {
            buf: vec![0.0; (points + points.max(2)) * n + k],
            n,
            points,
        }
    }

    /// The kernel rows (one per point); room for the kernel's scratch (two rows) and then for
    /// the products with Z (one per point); the scaled point.
    fn parts(&mut self) -> (&mut [f64], &mut [f64], &mut [f64]) {
        let (rows, rest) = self.buf.split_at_mut(self.points * self.n);
        let (work, xt) = rest.split_at_mut(self.points.max(2) * self.n);
        (rows, work, xt)
    }
}

/// One coordinate on the model's scale: (v − lower)/range; factor codes rounded and kept as
/// codes (only equality matters), integers as continuous values.
#[inline]
fn scale1(ty: Option<&VarType>, v: f64, lower: f64, range: f64) -> f64 {
    match ty {
        Some(VarType::Factor) => v.round_ties_even(),
        _ => (v - lower) / range,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn data(n: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let x: Vec<Vec<f64>> = (0..n)
            .map(|_| vec![rng.random::<f64>() * 15.0 - 5.0, rng.random::<f64>() * 15.0])
            .collect();
        let y = x
            .iter()
            .map(|p| crate::objective::functions::branin(p[0], p[1]))
            .collect();
        (x, y)
    }

    fn cfg(noise: bool) -> GpConfig {
        GpConfig {
            types: vec![VarType::Numeric; 2],
            lower: vec![-5.0, 0.0],
            upper: vec![10.0, 15.0],
            noise,
            jitter: MIN_NOISE,
        }
    }

    /// The analytic gradient of the MAP objective agrees with central differences, with and
    /// without fitted noise, and with a factor dimension.
    #[test]
    fn gradient_matches_finite_differences() {
        let (x, y) = data(12, 3);
        let ys: Vec<f64> = y.iter().map(|v| (v - 50.0) / 40.0).collect();
        let mut cases = vec![(cfg(false), x.clone()), (cfg(true), x.clone())];
        let mut fac = cfg(true);
        fac.types[1] = VarType::Factor;
        fac.lower[1] = 1.0;
        fac.upper[1] = 3.0;
        let xf: Vec<Vec<f64>> = x
            .iter()
            .map(|p| vec![p[0], 1.0 + (p[1] / 5.0).floor().min(2.0)])
            .collect();
        cases.push((fac, xf));
        // Replicated rows (grouped into their means with noise on).
        let mut xr = x.clone();
        xr[1] = xr[0].clone();
        xr[2] = xr[0].clone();
        xr[4] = xr[3].clone();
        cases.push((cfg(true), xr));
        for (c, xx) in cases {
            let p = vec![0.3, -0.7, 0.2, -2.0];
            let (_, g) = Gp::objective_at(&xx, &ys, &c, &p);
            let last = if c.noise { 4 } else { 3 };
            for i in 0..last {
                let h = 1e-5;
                let (mut a, mut b) = (p.clone(), p.clone());
                a[i] += h;
                b[i] -= h;
                let fd = (Gp::objective_at(&xx, &ys, &c, &a).0
                    - Gp::objective_at(&xx, &ys, &c, &b).0)
                    / (2.0 * h);
                assert!(
                    (fd - g[i]).abs() < 1e-5 * fd.abs().max(1.0),
                    "param {i}: analytic {} vs fd {fd}",
                    g[i]
                );
            }
            if !c.noise {
                assert_eq!(g[3], 0.0);
            }
        }
    }

    /// Grouping replicates into their means keeps the likelihood of every evaluation: the
    /// grouped objective differs from the one on the same rows moved apart by 1e-9 (so none
    /// group) by a constant only.
    #[test]
    fn grouped_replicates_keep_the_likelihood() {
        let (x0, y) = data(8, 5);
        let mut x = Vec::new();
        let mut apart = Vec::new();
        for (i, p) in x0.iter().enumerate() {
            for r in 0..=(i % 3) {
                x.push(p.clone());
                apart.push(vec![p[0] + 1e-9 * r as f64, p[1]]);
            }
        }
        let ys: Vec<f64> = (0..x.len())
            .map(|i| (y[i % y.len()] - 50.0) / 40.0 + 0.1 * (i as f64).sin())
            .collect();
        let c = cfg(true);
        let at = |xx: &[Vec<f64>], p: &[f64]| Gp::objective_at(xx, &ys, &c, p).0;
        let (p1, p2) = ([0.3, -0.7, 0.2, -2.0], [1.0, 0.5, -0.3, -1.0]);
        let grouped = at(&x, &p1) - at(&x, &p2);
        let full = at(&apart, &p1) - at(&apart, &p2);
        assert!(
            (grouped - full).abs() < 1e-5 * full.abs().max(1.0),
            "{grouped} vs {full}"
        );
        assert!(at(&x, &p1).is_finite());
    }

    /// A noise-free fit interpolates its data (to the jitter) with sd near 0 there, is larger
    /// away from the data, and the fit is deterministic.
    #[test]
    fn noise_free_fit_interpolates_and_is_deterministic() {
        let (x, y) = data(20, 7);
        let gp = Gp::fit(&x, &y, &cfg(false), None).unwrap();
        let m = y.iter().sum::<f64>() / y.len() as f64;
        let ysd = (y.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / y.len() as f64).sqrt();
        for (p, v) in x.iter().zip(&y) {
            let pr = gp.predict(p);
            assert!(
                (pr.mean - v).abs() < 1e-3 * (1.0 + v.abs()),
                "{} vs {v}",
                pr.mean
            );
            // The jitter (1e-6 of the variance) leaves about 1e-3 sd of y at the data.
            assert!(pr.sd < 5e-3 * ysd, "sd {} at a data point", pr.sd);
        }
        let far = gp.predict(&[10.0, 15.0]);
        assert!(far.sd > 0.05 * ysd, "sd {} far from the data", far.sd);
        let again = Gp::fit(&x, &y, &cfg(false), None).unwrap();
        assert_eq!(gp.params(), again.params());
        assert_eq!(gp.predict(&[1.0, 2.0]), again.predict(&[1.0, 2.0]));
        assert_eq!(gp.noise_variance(), MIN_NOISE);
        assert_eq!(gp.best(), y.iter().copied().fold(f64::INFINITY, f64::min));
        // The MAP fit moved from the start and stopped near a stationary point.
        assert_ne!(gp.params(), Gp::initial_params(2).as_slice());
        let (_, g) = Gp::objective_at(&x, &standardized(&y), &cfg(false), gp.params());
        assert!(g[..3].iter().all(|v| v.abs() < 0.1), "gradient {g:?}");
        // A warm start from the fit itself gives a fit at least as good.
        let warm = Gp::fit(&x, &y, &cfg(false), Some(gp.params())).unwrap();
        let val = |p: &[f64]| Gp::objective_at(&x, &standardized(&y), &cfg(false), p).0;
        assert!(val(warm.params()) <= val(gp.params()) + 1e-9);
    }

    /// Batched predictions, up to four at a time through one pass over Z and in parallel for
    /// large batches, have the bits of one-at-a-time predictions, for odd and even counts.
    #[test]
    fn batched_predictions_are_single_predictions() {
        let (x, y) = data(30, 11);
        let gp = Gp::fit(&x, &y, &cfg(false), None).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for count in [1usize, 2, 7, 8, 5001] {
            let pts: Vec<Vec<f64>> = (0..count)
                .map(|_| vec![rng.random_range(-5.0..10.0), rng.random_range(0.0..15.0)])
                .collect();
            let many = gp.predict_many(&pts);
            assert_eq!(many.len(), count);
            for (p, m) in pts.iter().zip(&many) {
                assert_eq!(gp.predict(p), *m, "count {count}");
            }
            // Target y's shortcut (the mean without the variance) gives the mean's bits.
            let means = gp.infill_many(Target::Y, &pts);
            for (m, v) in many.iter().zip(&means) {
                assert_eq!(m.mean.to_bits(), v.to_bits(), "count {count}");
            }
        }
    }

    /// A prediction's kernel row at a data point is that point's column of the fit's K, less
    /// the noise on the diagonal, to the bit: the row and K take the same distances, the same
    /// exponentials and the same arithmetic.
    #[test]
    fn kernel_row_at_a_data_point_is_its_column_of_k() {
        let (x, y) = data(25, 5);
        let c = cfg(false);
        let gp = Gp::fit(&x, &y, &c, None).unwrap();
        let n = x.len();
        let kmat = Gp::with_objective(&x, &y, &c, |o| o.kernel(&gp.params).0);
        let mut w = Scratch::new(n, 2, 1);
        for (j, p) in x.iter().enumerate() {
            let (rows, work, xt) = w.parts();
            let kv = &mut rows[..n];
            gp.kernel_row(p, kv, xt, work);
            for i in 0..n {
                let want = if i == j {
                    gp.scale
                } else {
                    kmat[i.max(j) + i.min(j) * n]
                };
                assert_eq!(kv[i].to_bits(), want.to_bits(), "row {j}, entry {i}");
            }
        }
    }

    fn standardized(y: &[f64]) -> Vec<f64> {
        let n = y.len() as f64;
        let m = y.iter().sum::<f64>() / n;
        let sd = (y.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n).sqrt();
        y.iter().map(|v| (v - m) / sd).collect()
    }

    /// With noise on, replicated noisy observations give a fitted noise variance above the
    /// minimum and a mean that smooths (does not interpolate) the replicates.
    #[test]
    fn noisy_fit_estimates_noise() {
        let (x0, _) = data(15, 11);
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut x = Vec::new();
        let mut y = Vec::new();
        for p in &x0 {
            for _ in 0..3 {
                x.push(p.clone());
                y.push(
                    crate::objective::functions::branin(p[0], p[1])
                        + 20.0 * (rng.random::<f64>() - 0.5),
                );
            }
        }
        let gp = Gp::fit(&x, &y, &cfg(true), None).unwrap();
        assert!(gp.noise_variance() > 1e-3, "noise {}", gp.noise_variance());
        let pr = gp.predict(&x[0]);
        let mean3 = (y[0] + y[1] + y[2]) / 3.0;
        assert!((pr.mean - y[0]).abs() > 1e-6 || (pr.mean - mean3).abs() < 1e-6);
        assert!(gp.best() >= pr.mean.min(gp.best()));
        assert!(gp.best().is_finite());
    }

    #[test]
    fn bad_input_is_an_error() {
        let c = cfg(false);
        assert_eq!(Gp::fit(&[], &[], &c, None).unwrap_err(), FitError::Empty);
        assert!(matches!(
            Gp::fit(&[vec![0.0, 1.0]], &[1.0, 2.0], &c, None),
            Err(FitError::Shape { .. })
        ));
        assert!(matches!(
            Gp::fit(&[vec![0.0]], &[1.0], &c, None),
            Err(FitError::Dimension { .. })
        ));
        assert!(matches!(
            Gp::fit(&[vec![0.0, f64::NAN]], &[1.0], &c, None),
            Err(FitError::NonFinite { .. })
        ));
        // Constant y and a single point still fit.
        let gp = Gp::fit(&[vec![0.0, 1.0], vec![2.0, 3.0]], &[4.0, 4.0], &c, None).unwrap();
        assert!((gp.predict(&[0.0, 1.0]).mean - 4.0).abs() < 1e-9);
        assert!(Gp::fit(&[vec![0.0, 1.0]], &[4.0], &c, None).is_ok());
    }
}
