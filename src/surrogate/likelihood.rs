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
//! - the squared per-dimension distances of all pairs are computed once per fit
//!   ([`Distances`]); a likelihood evaluation allocates nothing (it reuses a [`Workspace`]).
//!
//! Penalties, in the reference's order (`penval = n·ln var(y) + 1e4`):
//! - θ = 0 or θ/λ infinite → 1e4;
//! - rcond(Ψ) < 1e-10 → `penval − log10(rcond)`. **rcond is estimated** as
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

/// Squared per-dimension distances of every pair i > j, in the order `(1,0), (2,0), (2,1), …`,
/// `k` values per pair; Hamming (0/1) for factor dimensions. Built once per fit.
#[derive(Debug, Clone)]
pub struct Distances {
    pub n: usize,
    pub k: usize,
    pub d2: Vec<f64>,
}

impl Distances {
    /// `xs`: n rows of k scaled coordinates (row-major).
    pub fn new(xs: &[f64], n: usize, k: usize, types: &[VarType]) -> Distances {
        let mut d2 = Vec::with_capacity(n * n.saturating_sub(1) / 2 * k);
        for i in 1..n {
            for j in 0..i {
                for l in 0..k {
                    let (a, b) = (xs[i * k + l], xs[j * k + l]);
                    d2.push(if types.get(l) == Some(&VarType::Factor) {
                        if a != b { 1.0 } else { 0.0 }
                    } else {
                        (a - b) * (a - b)
                    });
                }
            }
        }
        Distances { n, k, d2 }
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

/// Fills `ws.psi` with Ψ (row-major, full) for linear-scale θ and λ; returns ‖Ψ‖₁.
pub fn build_psi(
    dist: &Distances,
    theta: &[f64],
    lambda: f64,
    psi: &mut [f64],
    colsum: &mut [f64],
) -> f64 {
    let (n, k) = (dist.n, dist.k);
    colsum.fill(0.0);
    let mut p = 0;
    for i in 0..n {
        for j in 0..i {
            let d = &dist.d2[p * k..p * k + k];
            let mut s = 0.0;
            for l in 0..k {
                s += theta[l] * d[l];
            }
            let v = (-s).exp();
            psi[i * n + j] = v;
            psi[j * n + i] = v;
            colsum[i] += v;
            colsum[j] += v;
            p += 1;
        }
        psi[i * n + i] = 1.0 + lambda;
    }
    let mut norm = 0.0f64;
    for c in colsum.iter() {
        norm = norm.max(c + 1.0 + lambda);
    }
    norm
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
    let norm1 = build_psi(dist, theta, lambda, &mut ws.psi, &mut ws.colsum);
    if !linalg::cholesky(&mut ws.psi, n) {
        // Rebuild Ψ (the failed factorization overwrote it) and follow R's order: rcond first.
        build_psi(dist, theta, lambda, &mut ws.psi, &mut ws.colsum);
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
    let est = linalg::inv_norm1_estimate(
        n,
        &mut |b: &mut [f64]| linalg::chol_solve(l, n, b),
        &mut ws.x,
        &mut ws.xi,
        &mut ws.z,
    );
    let mut rcond = 1.0 / (norm1 * est);
    if rcond.is_nan() {
        rcond = 0.0;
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
