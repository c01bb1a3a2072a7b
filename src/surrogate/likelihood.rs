//! SPOT's `krigingLikelihood`: the concentrated negative log-likelihood of ordinary Kriging
//! with a Gaussian kernel and an optional nugget, with the reference's penalty ladder
//! (reference §4.3).
//!
//! `NegLnLike = n·ln σ̂² + ln|Ψ|` with `μ̂ = 1ᵀΨ⁻¹y / 1ᵀΨ⁻¹1`, `σ̂² = (y − 1μ̂)ᵀΨ⁻¹(y − 1μ̂)/n`.
//!
//! How it is computed (same values, different route from R's explicit inverse):
//! - one Cholesky factor `Ψ = L Lᵀ` and two forward solves, `u₁ = L⁻¹1`, `u_y = L⁻¹y`; then
//!   `1ᵀΨ⁻¹1 = |u₁|²`, `1ᵀΨ⁻¹y = u₁·u_y`, `σ̂² = |u_y − μ̂u₁|²/n`. No n×n inverse is formed, and
//!   σ̂² is a sum of squares, so SPOT's "σ̂² < 0" branch cannot occur;
//! - the scaled coordinates are laid out once per fit for vectorized distance sums
//!   ([`Distances`]); a likelihood evaluation allocates nothing (it reuses a [`Workspace`]).
//!
//! Penalties, in the reference's order (`penval = n·ln var(y) + 1e4`):
//! - θ = 0 or θ/λ infinite → 1e4;
//! - rcond(Ψ) < 1e-10 → `penval − log10(rcond)`. Where the nugget alone proves rcond ≥ 1e-10
//!   ([`rcond_lower_bound`]) the test passes without estimating; otherwise **rcond is estimated** as
//!   `1 / (‖Ψ‖₁ · est‖Ψ⁻¹‖₁)` with Hager–Higham's 1-norm estimator (LAPACK `dlacn2`) driven by
//!   Cholesky solves: the quantity R's `rcond` (LAPACK `dgecon` on an LU factor) estimates,
//!   by the same estimator, at O(n²) per evaluation instead of an SVD. The ratio of extreme
//!   Cholesky diagonals was rejected: it can overestimate rcond by orders of magnitude;
//! - the Cholesky factorization fails → R's ladder would have tested rcond first, so rcond is
//!   estimated from an LU factor and, if ≥ 1e-10, `penval − log10(min eigenvalue)` follows;
//! - 1ᵀΨ⁻¹1 = 0 or μ̂ not finite → penval; a non-finite result → 1e4.
//!
//! Deviation: SPOT's `penval` is −∞ or NaN when var(y) = 0 or n = 1 (so an ill-conditioned Ψ
//! would win the fit); here `ln var(y)` counts as 0 then, i.e. `penval = 1e4`. SPOT's
//! "any Ψ entry infinite" check is subsumed: with finite θ and λ every entry lies in [0, 1+λ].

use super::linalg;
use crate::plan::VarType;

/// What the kernel distances are computed from: the scaled coordinates, dimension-major
/// (`cols[l·n + i]`), and which dimensions are factors (Hamming distance). Built once per fit.
///
/// The squared distances are recomputed in every likelihood evaluation rather than stored:
/// the stored tensor (k·n(n−1)/2 doubles, 2.1 MB at n = 300, k = 6) has to stream from memory
/// each time, while the coordinates stay in L1 and the recomputation vectorizes. Measured
/// (thread CPU time, loaded machine) at n = 300: Ψ in about 0.14 ms instead of 0.16 ms. The
/// values are bit-identical either way.
#[derive(Debug, Clone)]
pub struct Distances {
    pub n: usize,
    pub k: usize,
    pub cols: Vec<f64>,
    pub factor: Vec<bool>,
}

impl Distances {
    /// `xs`: n rows of k scaled coordinates (row-major).
    pub fn new(xs: &[f64], n: usize, k: usize, types: &[VarType]) -> Distances {
        let mut cols = vec![0.0; n * k];
        for i in 0..n {
            for l in 0..k {
                cols[l * n + i] = xs[i * k + l];
            }
        }
        let factor = (0..k)
            .map(|l| types.get(l) == Some(&VarType::Factor))
            .collect();
        Distances { n, k, cols, factor }
    }
}

/// Reusable buffers of one likelihood evaluation (n² + 5n doubles).
#[derive(Debug, Clone)]
pub struct Workspace {
    /// Ψ, then its Cholesky factor (row-major, lower triangle).
    pub psi: Vec<f64>,
    pub u1: Vec<f64>,
    pub uy: Vec<f64>,
    x: Vec<f64>,
    xi: Vec<f64>,
    z: Vec<f64>,
    colsum: Vec<f64>,
}

impl Workspace {
    pub fn new(n: usize) -> Workspace {
        Workspace {
            psi: vec![0.0; n * n],
            u1: vec![0.0; n],
            uy: vec![0.0; n],
            x: vec![0.0; n],
            xi: vec![0.0; n],
            z: vec![0.0; n],
            colsum: vec![0.0; n],
        }
    }
}

/// Why an evaluation returned a penalty instead of the likelihood.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Penalty {
    BadParameter,
    IllConditioned,
    NotPositiveDefinite,
    ZeroSum,
    BadMu,
    NonFinite,
}

/// The outcome of one evaluation. When `penalty` is `None`, `ws.psi` holds the Cholesky
/// factor of Ψ and `ws.uy` holds `L⁻¹(y − 1μ̂)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Likelihood {
    pub neg_ln_like: f64,
    pub penalty: Option<Penalty>,
    pub mu: f64,
    pub sigma2: f64,
    /// The rcond estimate, or the guaranteed lower bound where that sufficed (NaN where not
    /// reached).
    pub rcond: f64,
}

/// SPOT's penalty base: `n·ln var(y) + 1e4`, with `ln var(y)` taken as 0 where var(y) is 0 or
/// undefined (see the module docs).
pub fn penalty_base(y: &[f64]) -> f64 {
    let n = y.len() as f64;
    if y.len() < 2 {
        return 1e4;
    }
    let m = y.iter().sum::<f64>() / n;
    let var = y.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0);
    let lv = var.ln();
    if lv.is_finite() { n * lv + 1e4 } else { 1e4 }
}

/// Fills `psi` with Ψ for linear-scale θ and λ: the lower triangle and diagonal, and the
/// upper triangle too when `full` (the Cholesky factorization reads only the lower one).
/// Returns ‖Ψ‖₁ (every entry is non-negative, so it is the largest column sum).
pub fn build_psi(
    dist: &Distances,
    theta: &[f64],
    lambda: f64,
    psi: &mut [f64],
    colsum: &mut [f64],
    full: bool,
) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if linalg::fast_kernels() {
        // SAFETY: the CPU supports AVX2 and FMA (checked at run time just above).
        return unsafe { build_psi_avx2(dist, theta, lambda, psi, colsum, full) };
    }
    build_psi_kernel(dist, theta, lambda, psi, colsum, full)
}

/// [`build_psi`] compiled for AVX2 (no fused operations: the same bits as the portable path).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn build_psi_avx2(
    dist: &Distances,
    theta: &[f64],
    lambda: f64,
    psi: &mut [f64],
    colsum: &mut [f64],
    full: bool,
) -> f64 {
    build_psi_kernel(dist, theta, lambda, psi, colsum, full)
}

#[inline(always)]
fn build_psi_kernel(
    dist: &Distances,
    theta: &[f64],
    lambda: f64,
    psi: &mut [f64],
    colsum: &mut [f64],
    full: bool,
) -> f64 {
    let (n, k) = (dist.n, dist.k);
    colsum.fill(0.0);
    for i in 0..n {
        let row = &mut psi[i * n..i * n + i];
        row.fill(0.0);
        for (l, &t) in theta.iter().enumerate().take(k) {
            let col = &dist.cols[l * n..l * n + i];
            let xi = dist.cols[l * n + i];
            if dist.factor[l] {
                for (r, c) in row.iter_mut().zip(col) {
                    *r += t * if *c != xi { 1.0 } else { 0.0 };
                }
            } else {
                for (r, c) in row.iter_mut().zip(col) {
                    let d = c - xi;
                    *r += t * (d * d);
                }
            }
        }
        linalg::exp_neg(row);
        let mut s = 0.0;
        for (c, v) in colsum[..i].iter_mut().zip(row.iter()) {
            *c += v;
            s += v;
        }
        colsum[i] += s;
        psi[i * n + i] = 1.0 + lambda;
    }
    if full {
        for i in 0..n {
            for j in 0..i {
                psi[j * n + i] = psi[i * n + j];
            }
        }
    }
    let mut norm = 0.0f64;
    for c in colsum.iter() {
        norm = norm.max(c + 1.0 + lambda);
    }
    norm
}

/// A guaranteed lower bound of rcond₁(Ψ) = 1/(‖Ψ‖₁‖Ψ⁻¹‖₁), from the nugget alone: the kernel
/// part of Ψ is positive semi-definite (Gaussian and Hamming kernels are), so every eigenvalue
/// of Ψ is at least λ, less the round-off n·ε·‖Ψ‖₁ of the computed entries; and
/// ‖Ψ⁻¹‖₁ ≤ √n·‖Ψ⁻¹‖₂. Where this bound is ≥ 1e-10, R's estimate (which never falls below
/// the true rcond, the estimator under-estimating ‖Ψ⁻¹‖₁) passes the test too, so the
/// estimator can be skipped without changing any decision. With SPOT's λ ≥ 1e-6 that holds
/// up to n ≈ 450.
pub fn rcond_lower_bound(n: usize, lambda: f64, norm1: f64) -> f64 {
    let nf = n as f64;
    let lmin = lambda - nf * f64::EPSILON * norm1;
    if lmin > 0.0 {
        lmin / (nf.sqrt() * norm1)
    } else {
        0.0
    }
}

/// θ (linear) and λ from the parameter vector `[log10 θ_1..k, (log10 λ)]`.
pub fn unpack(params: &[f64], k: usize, use_lambda: bool, theta: &mut [f64]) -> f64 {
    for l in 0..k {
        theta[l] = 10f64.powf(params[l]);
    }
    if use_lambda {
        10f64.powf(params[k])
    } else {
        0.0
    }
}

/// One likelihood evaluation at `params = [log10 θ_1..k, (log10 λ)]`.
pub fn evaluate(
    dist: &Distances,
    y: &[f64],
    params: &[f64],
    use_lambda: bool,
    penval: f64,
    ws: &mut Workspace,
) -> Likelihood {
    let (n, k) = (dist.n, dist.k);
    let pen = |v: f64, why: Penalty, rcond: f64| Likelihood {
        neg_ln_like: v,
        penalty: Some(why),
        mu: f64::NAN,
        sigma2: f64::NAN,
        rcond,
    };
    let mut theta_buf = [0.0f64; 64];
    let mut theta_vec;
    let theta: &mut [f64] = if k <= 64 {
        &mut theta_buf[..k]
    } else {
        theta_vec = vec![0.0; k];
        &mut theta_vec
    };
    let lambda = unpack(params, k, use_lambda, theta);
    if theta.iter().any(|&t| t == 0.0 || t.is_infinite())
        || lambda.is_infinite()
        || theta.iter().any(|t| t.is_nan())
        || lambda.is_nan()
    {
        return pen(1e4, Penalty::BadParameter, f64::NAN);
    }
    let norm1 = build_psi(dist, theta, lambda, &mut ws.psi, &mut ws.colsum, false);
    if !linalg::cholesky(&mut ws.psi, n) {
        // Rebuild Ψ (the failed factorization overwrote it) and follow R's order: rcond first.
        build_psi(dist, theta, lambda, &mut ws.psi, &mut ws.colsum, true);
        let m = nalgebra::DMatrix::from_row_slice(n, n, &ws.psi);
        let lu = m.clone().lu();
        let mut rcond = 0.0;
        if !lu.is_invertible() {
            rcond = 0.0;
        } else {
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
                &mut ws.x,
                &mut ws.xi,
                &mut ws.z,
            );
            let r = 1.0 / (norm1 * est);
            if r.is_finite() {
                rcond = r;
            }
        }
        if rcond < 1e-10 {
            return pen(penval - rcond.log10(), Penalty::IllConditioned, rcond);
        }
        let eig = m.symmetric_eigenvalues().min();
        return pen(penval - eig.log10(), Penalty::NotPositiveDefinite, rcond);
    }
    let l = &ws.psi;
    let mut rcond = rcond_lower_bound(n, lambda, norm1);
    if rcond < 1e-10 {
        let est = linalg::inv_norm1_estimate(
            n,
            &mut |b: &mut [f64]| linalg::chol_solve(l, n, b),
            &mut ws.x,
            &mut ws.xi,
            &mut ws.z,
        );
        rcond = 1.0 / (norm1 * est);
        if rcond.is_nan() {
            rcond = 0.0;
        }
    }
    if rcond < 1e-10 {
        return pen(penval - rcond.log10(), Penalty::IllConditioned, rcond);
    }
    let ln_det = linalg::chol_ln_det(l, n);
    ws.u1.fill(1.0);
    linalg::forward(l, n, &mut ws.u1);
    let psisum = linalg::dot(&ws.u1, &ws.u1);
    if psisum == 0.0 {
        return pen(penval, Penalty::ZeroSum, rcond);
    }
    ws.uy.copy_from_slice(y);
    linalg::forward(l, n, &mut ws.uy);
    let mu = linalg::dot(&ws.u1, &ws.uy) / psisum;
    if !mu.is_finite() {
        return pen(penval, Penalty::BadMu, rcond);
    }
    for (z, u) in ws.uy.iter_mut().zip(&ws.u1) {
        *z -= mu * u;
    }
    let sigma2 = linalg::dot(&ws.uy, &ws.uy) / n as f64;
    let nll = n as f64 * sigma2.ln() + ln_det;
    Likelihood {
        neg_ln_like: if nll.is_finite() { nll } else { 1e4 },
        penalty: if nll.is_finite() {
            None
        } else {
            Some(Penalty::NonFinite)
        },
        mu,
        sigma2,
        rcond,
    }
}
