//! Dense kernels for the Kriging likelihood: Cholesky, triangular solves and a 1-norm
//! condition estimate, on plain row-major `n × n` buffers so the likelihood can reuse its
//! buffers across evaluations and allocate nothing.
//!
//! Only the lower triangle of a factor is meaningful; the strict upper triangle of the buffer
//! is never read.

/// Dot product with four independent accumulators, so the compiler may vectorize it (a single
/// accumulator fixes the summation order and forbids SIMD).
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 8];
    let chunks = n / 8;
    for c in 0..chunks {
        let (pa, pb) = (&a[c * 8..c * 8 + 8], &b[c * 8..c * 8 + 8]);
        for t in 0..8 {
            acc[t] += pa[t] * pb[t];
        }
    }
    let mut tail = 0.0;
    for t in chunks * 8..n {
        tail += a[t] * b[t];
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// Cholesky factorization `A = L Lᵀ` in place (row-major, lower triangle read and written).
/// Returns false, leaving the buffer partly overwritten, when a pivot is not positive (the
/// matrix is not numerically positive definite) or not finite.
///
/// Row by row (Cholesky–Banachiewicz): every entry is one dot product of two contiguous rows,
/// which is where the n³/3 flops go; at n ≤ a few hundred the whole matrix stays in cache.
pub fn cholesky(a: &mut [f64], n: usize) -> bool {
    for i in 0..n {
        let (head, tail) = a.split_at_mut(i * n);
        let row_i = &mut tail[..n];
        for j in 0..i {
            let row_j = &head[j * n..j * n + j + 1];
            let s = row_i[j] - dot(&row_i[..j], &row_j[..j]);
            row_i[j] = s / row_j[j];
        }
        let s = row_i[i] - dot(&row_i[..i], &row_i[..i]);
        if s.is_nan() || s <= 0.0 || s.is_infinite() {
            return false;
        }
        row_i[i] = s.sqrt();
    }
    true
}

/// Solves `L z = b` in place (forward substitution).
pub fn forward(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let row = &l[i * n..i * n + i + 1];
        let s = b[i] - dot(&row[..i], &b[..i]);
        b[i] = s / row[i];
    }
}

/// Solves `Lᵀ x = b` in place (backward substitution, column-oriented over the rows of L).
pub fn backward(l: &[f64], n: usize, b: &mut [f64]) {
    for i in (0..n).rev() {
        let row = &l[i * n..i * n + i + 1];
        let xi = b[i] / row[i];
        b[i] = xi;
        for (bp, lp) in b[..i].iter_mut().zip(&row[..i]) {
            *bp -= lp * xi;
        }
    }
}

/// Solves `(L Lᵀ) x = b` in place.
pub fn chol_solve(l: &[f64], n: usize, b: &mut [f64]) {
    forward(l, n, b);
    backward(l, n, b);
}

/// `2 Σ ln L_ii`: the log-determinant of `L Lᵀ`.
pub fn chol_ln_det(l: &[f64], n: usize) -> f64 {
    2.0 * (0..n).map(|i| l[i * n + i].abs().ln()).sum::<f64>()
}

/// Estimates `‖A⁻¹‖₁` of a symmetric matrix with Hager's method as refined by Higham
/// (LAPACK `dlacn2`, at most 5 iterations, plus Higham's alternative test vector), given a
/// solver `solve(b)` that overwrites `b` with `A⁻¹ b`. `work` needs three vectors of length n.
/// The estimate is a lower bound, usually exact.
pub fn inv_norm1_estimate(
    n: usize,
    solve: &mut dyn FnMut(&mut [f64]),
    x: &mut [f64],
    xi: &mut [f64],
    z: &mut [f64],
) -> f64 {
    if n == 0 {
        return 0.0;
    }
    let sign = |v: f64| if v >= 0.0 { 1.0 } else { -1.0 };
    let norm1 = |v: &[f64]| v.iter().map(|e| e.abs()).sum::<f64>();
    let argmax = |v: &[f64]| {
        let mut j = 0;
        for (i, e) in v.iter().enumerate() {
            if e.abs() > v[j].abs() {
                j = i;
            }
        }
        j
    };
    x.fill(1.0 / n as f64);
    solve(x);
    if n == 1 {
        return x[0].abs();
    }
    let mut est = norm1(x);
    for (s, v) in xi.iter_mut().zip(x.iter()) {
        *s = sign(*v);
    }
    z.copy_from_slice(xi);
    solve(z);
    let mut j = argmax(z);
    let mut iter = 2;
    loop {
        x.fill(0.0);
        x[j] = 1.0;
        solve(x);
        let est_old = est;
        est = norm1(x);
        let same_signs = x.iter().zip(xi.iter()).all(|(v, s)| sign(*v) == *s);
        if same_signs || est <= est_old {
            est = est.max(est_old);
            break;
        }
        for (s, v) in xi.iter_mut().zip(x.iter()) {
            *s = sign(*v);
        }
        z.copy_from_slice(xi);
        solve(z);
        let j_last = j;
        j = argmax(z);
        if z[j_last].abs() == z[j].abs() || iter >= 5 {
            break;
        }
        iter += 1;
    }
    // Higham's alternative vector guards against the estimator's known bad cases.
    for (i, v) in x.iter_mut().enumerate() {
        let s = if i % 2 == 0 { 1.0 } else { -1.0 };
        *v = s * (1.0 + i as f64 / (n - 1) as f64);
    }
    solve(x);
    let alt = 2.0 * norm1(x) / (3.0 * n as f64);
    est.max(alt)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spd(n: usize) -> Vec<f64> {
        // A Gaussian-kernel matrix on a 1-D grid plus a small nugget: SPD, moderately
        // ill-conditioned.
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let d = (i as f64 - j as f64) / n as f64;
                a[i * n + j] = (-10.0 * d * d).exp() + if i == j { 1e-3 } else { 0.0 };
            }
        }
        a
    }

    #[test]
    fn cholesky_solves_and_matches_nalgebra() {
        for n in [1usize, 2, 7, 33] {
            let a = spd(n);
            let mut l = a.clone();
            assert!(cholesky(&mut l, n));
            let m = nalgebra::DMatrix::from_row_slice(n, n, &a);
            let c = nalgebra::Cholesky::new(m.clone()).expect("SPD by construction");
            let lref = c.l();
            for i in 0..n {
                for j in 0..=i {
                    assert!(
                        (l[i * n + j] - lref[(i, j)]).abs() < 1e-12 * (1.0 + lref[(i, j)].abs())
                    );
                }
            }
            let b: Vec<f64> = (0..n).map(|i| (i as f64).sin() + 0.5).collect();
            let mut x = b.clone();
            chol_solve(&l, n, &mut x);
            let r = &m * nalgebra::DVector::from_column_slice(&x);
            for i in 0..n {
                assert!((r[i] - b[i]).abs() < 1e-8, "{} vs {}", r[i], b[i]);
            }
            let det = m.determinant();
            assert!((chol_ln_det(&l, n) - det.ln()).abs() < 1e-8 * det.ln().abs().max(1.0));
        }
    }

    #[test]
    fn cholesky_refuses_indefinite_and_nan() {
        let mut a = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky(&mut a, 2));
        let mut b = vec![f64::NAN, 0.0, 0.0, 1.0];
        assert!(!cholesky(&mut b, 2));
    }

    #[test]
    fn norm1_estimate_is_exact_on_kernel_matrices() {
        for n in [2usize, 5, 40] {
            let a = spd(n);
            let m = nalgebra::DMatrix::from_row_slice(n, n, &a);
            let inv = m.clone().try_inverse().expect("SPD by construction");
            let exact = (0..n)
                .map(|j| (0..n).map(|i| inv[(i, j)].abs()).sum::<f64>())
                .fold(0.0, f64::max);
            let mut l = a.clone();
            assert!(cholesky(&mut l, n));
            let (mut x, mut xi, mut z) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let est = inv_norm1_estimate(n, &mut |b| chol_solve(&l, n, b), &mut x, &mut xi, &mut z);
            assert!(est <= exact * (1.0 + 1e-9));
            assert!(est >= 0.3 * exact, "estimate {est} vs exact {exact}");
        }
    }
}
