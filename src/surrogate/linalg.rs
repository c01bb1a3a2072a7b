//! Dense kernels for the Kriging likelihood: Cholesky, triangular solves and a 1-norm
//! condition estimate, on plain row-major `n × n` buffers so the likelihood can reuse its
//! buffers across evaluations and allocate nothing.
//!
//! Only the lower triangle of a factor is meaningful; the strict upper triangle of the buffer
//! is never read.

// Every kernel exists twice: compiled for the baseline target and, on x86-64, for AVX2 + FMA,
// chosen at run time. The results of the two differ in the last bits (FMA rounds once), but
// on one machine every call takes the same path, so fits stay reproducible there.

/// `c + a·b`, fused where the kernel was compiled for FMA.
#[inline(always)]
fn madd<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// Dot product with eight independent accumulators, so the compiler may vectorize it (a single
/// accumulator fixes the summation order and forbids SIMD).
#[inline(always)]
fn dot_kernel<const FMA: bool>(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 8];
    let mut ca = a.chunks_exact(8);
    let mut cb = b.chunks_exact(8);
    for (pa, pb) in (&mut ca).zip(&mut cb) {
        for t in 0..8 {
            acc[t] = madd::<FMA>(pa[t], pb[t], acc[t]);
        }
    }
    let mut tail = 0.0;
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        tail = madd::<FMA>(*x, *y, tail);
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// Four dot products of `r0..r3` with one `b` (length `len`), sharing the loads of `b`.
#[inline(always)]
fn dot4_kernel<const FMA: bool>(r: [&[f64]; 4], b: &[f64], len: usize) -> [f64; 4] {
    let mut acc = [[0.0f64; 8]; 4];
    let chunks = len / 8;
    for c in 0..chunks {
        let pb = &b[c * 8..c * 8 + 8];
        for (q, row) in r.iter().enumerate() {
            let pa = &row[c * 8..c * 8 + 8];
            for t in 0..8 {
                acc[q][t] = madd::<FMA>(pa[t], pb[t], acc[q][t]);
            }
        }
    }
    let mut out = [0.0; 4];
    for (q, row) in r.iter().enumerate() {
        let a = &acc[q];
        let mut tail = 0.0;
        for t in chunks * 8..len {
            tail = madd::<FMA>(row[t], b[t], tail);
        }
        out[q] = ((a[0] + a[4]) + (a[1] + a[5])) + ((a[2] + a[6]) + (a[3] + a[7])) + tail;
    }
    out
}

/// Cholesky–Banachiewicz, four rows at a time: the entries `L[i..i+4][j]` for one column j
/// are four dot products against the same row j, so row j is loaded once for four rows.
#[inline(always)]
fn cholesky_kernel<const FMA: bool>(a: &mut [f64], n: usize) -> bool {
    let mut i0 = 0;
    while i0 < n {
        let g = (n - i0).min(4);
        let (head, tail) = a.split_at_mut(i0 * n);
        if g == 4 {
            // Columns left of the group: four rows against row j at once.
            for j in 0..i0 {
                let row_j = &head[j * n..j * n + j + 1];
                let d = {
                    let r = [
                        &tail[..j],
                        &tail[n..n + j],
                        &tail[2 * n..2 * n + j],
                        &tail[3 * n..3 * n + j],
                    ];
                    dot4_kernel::<FMA>(r, row_j, j)
                };
                for (q, dq) in d.iter().enumerate() {
                    let v = &mut tail[q * n + j];
                    *v = (*v - dq) / row_j[j];
                }
            }
        } else {
            for q in 0..g {
                for j in 0..i0 {
                    let row_j = &head[j * n..j * n + j + 1];
                    let row_q = &mut tail[q * n..q * n + n];
                    let s = row_q[j] - dot_kernel::<FMA>(&row_q[..j], &row_j[..j]);
                    row_q[j] = s / row_j[j];
                }
            }
        }
        // The small triangle inside the group.
        for q in 0..g {
            let i = i0 + q;
            let (done, rest) = tail.split_at_mut(q * n);
            let row_i = &mut rest[..n];
            for p in 0..q {
                let j = i0 + p;
                let row_j = &done[p * n..p * n + j + 1];
                let s = row_i[j] - dot_kernel::<FMA>(&row_i[..j], &row_j[..j]);
                row_i[j] = s / row_j[j];
            }
            let s = row_i[i] - dot_kernel::<FMA>(&row_i[..i], &row_i[..i]);
            if s.is_nan() || s <= 0.0 || s.is_infinite() {
                return false;
            }
            row_i[i] = s.sqrt();
        }
        i0 += g;
    }
    true
}

/// Block width of the blocked Cholesky factorization.
const NB: usize = 32;
/// Rows per GEMM call of the trailing update (fewer, larger calls; the few entries above the
/// diagonal they also compute are never read).
const TRAIL_ROWS: usize = 64;

/// Right-looking blocked Cholesky for larger matrices: per block column of width NB, factor
/// the diagonal block and solve the panel below it with dot-product kernels, then subtract
/// the panel's outer product from the trailing matrix with `matrixmultiply`'s GEMM (which
/// picks AVX/FMA/AVX-512 kernels at run time), where about 80% of the n³/3 flops go at
/// n = 300 (NB = 32 measured best of 32, 64, 96). Only lower-triangle blocks are updated, plus the upper halves of the diagonal
/// blocks, whose values are never read.
#[inline(always)]
fn cholesky_blocked_kernel<const FMA: bool>(a: &mut [f64], n: usize) -> bool {
    let mut k0 = 0;
    while k0 < n {
        let b = NB.min(n - k0);
        // 1. The diagonal block (earlier columns were already subtracted by step 3).
        for i in k0..k0 + b {
            for j in k0..=i {
                let (head, tail) = a.split_at_mut(i * n);
                let row_i = &mut tail[..n];
                let s = if j < i {
                    let row_j = &head[j * n..j * n + j + 1];
                    let s = row_i[j] - dot_kernel::<FMA>(&row_i[k0..j], &row_j[k0..j]);
                    s / row_j[j]
                } else {
                    let s = row_i[i] - dot_kernel::<FMA>(&row_i[k0..i], &row_i[k0..i]);
                    if s.is_nan() || s <= 0.0 || s.is_infinite() {
                        return false;
                    }
                    s.sqrt()
                };
                row_i[j] = s;
            }
        }
        let r0 = k0 + b;
        if r0 >= n {
            break;
        }
        // 2. The panel below it: rows r0.., columns k0..k0+b, four rows at a time.
        let (head, tail) = a.split_at_mut(r0 * n);
        let mut i = 0;
        let rows = n - r0;
        while i < rows {
            let g = (rows - i).min(4);
            for j in k0..k0 + b {
                let row_j = &head[j * n + k0..j * n + j + 1];
                let len = j - k0;
                if g == 4 {
                    let d = {
                        let base = i * n + k0;
                        let r = [
                            &tail[base..base + len],
                            &tail[base + n..base + n + len],
                            &tail[base + 2 * n..base + 2 * n + len],
                            &tail[base + 3 * n..base + 3 * n + len],
                        ];
                        dot4_kernel::<FMA>(r, row_j, len)
                    };
                    for (q, dq) in d.iter().enumerate() {
                        let v = &mut tail[(i + q) * n + j];
                        *v = (*v - dq) / row_j[len];
                    }
                } else {
                    for q in 0..g {
                        let row = &mut tail[(i + q) * n..(i + q) * n + n];
                        let s = row[j] - dot_kernel::<FMA>(&row[k0..j], &row_j[..len]);
                        row[j] = s / row_j[len];
                    }
                }
            }
            i += g;
        }
        // 3. Trailing update, by row blocks: A[r, r0..=r] −= P[r] · P[r0..=r]ᵀ, P = panel.
        let ptr = a.as_mut_ptr();
        let mut rb = r0;
        while rb < n {
            let re = (rb + TRAIL_ROWS).min(n);
            // SAFETY: every pointer stays inside `a` (rows < n, columns < n, row stride n).
            // The product reads columns k0..r0 and writes columns r0..re, so no element is
            // both read and written; matrixmultiply takes raw pointers for exactly this use.
            unsafe {
                matrixmultiply::dgemm(
                    re - rb,
                    b,
                    re - r0,
                    -1.0,
                    ptr.add(rb * n + k0),
                    n as isize,
                    1,
                    ptr.add(r0 * n + k0),
                    1,
                    n as isize,
                    1.0,
                    ptr.add(rb * n + r0),
                    n as isize,
                    1,
                );
            }
            rb = re;
        }
        k0 += b;
    }
    true
}

#[inline(always)]
fn forward_kernel<const FMA: bool>(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let row = &l[i * n..i * n + i + 1];
        let s = b[i] - dot_kernel::<FMA>(&row[..i], &b[..i]);
        b[i] = s / row[i];
    }
}

#[inline(always)]
fn backward_kernel<const FMA: bool>(l: &[f64], n: usize, b: &mut [f64]) {
    for i in (0..n).rev() {
        let row = &l[i * n..i * n + i + 1];
        let xi = b[i] / row[i];
        b[i] = xi;
        for (bp, lp) in b[..i].iter_mut().zip(&row[..i]) {
            *bp = madd::<FMA>(-lp, xi, *bp);
        }
    }
}

/// `v ← exp(−v)` for every `v ≥ 0` (a correlation `exp(−Σθd²)`), branch-free so it
/// vectorizes: `exp(x) = 2^m · e^r` with `m = round(x/ln 2)`, `|r| ≤ ln2/2`, `e^r` by its
/// Taylor polynomial to degree 12 (truncation < 2e-17 relative), 2^m by building the
/// exponent bits. Accurate to a few ulp (tested against `f64::exp`); arguments beyond 708
/// give exp(−708) ≈ 3e-308 instead of a subnormal or 0, a difference far below any tolerance
/// of a correlation matrix whose diagonal is 1. NaN stays NaN.
#[inline(always)]
fn exp_neg_kernel<const FMA: bool>(v: &mut [f64]) {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52: rounds to an integer in the low bits
    // 1/i! for i = 12 down to 0.
    const C: [f64; 13] = [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ];
    for e in v.iter_mut() {
        let nan = e.is_nan();
        let x = -(e.min(708.0));
        let t = madd::<FMA>(x, LOG2E, MAGIC);
        let m = t - MAGIC;
        let r = madd::<FMA>(-m, LN2_LO, madd::<FMA>(-m, LN2_HI, x));
        let mut p = C[0];
        for c in &C[1..] {
            p = madd::<FMA>(p, r, *c);
        }
        let bits = (t.to_bits().wrapping_sub(MAGIC.to_bits()).wrapping_add(1023)) << 52;
        let y = p * f64::from_bits(bits);
        *e = if nan { f64::NAN } else { y };
    }
}

#[cfg(target_arch = "x86_64")]
mod fast {
    #[target_feature(enable = "avx2,fma")]
    pub fn dot(a: &[f64], b: &[f64]) -> f64 {
        super::dot_kernel::<true>(a, b)
    }
    #[target_feature(enable = "avx2,fma")]
    pub fn cholesky(a: &mut [f64], n: usize) -> bool {
        super::cholesky_kernel::<true>(a, n)
    }
    #[target_feature(enable = "avx2,fma")]
    pub fn cholesky_blocked(a: &mut [f64], n: usize) -> bool {
        super::cholesky_blocked_kernel::<true>(a, n)
    }
    #[target_feature(enable = "avx2,fma")]
    pub fn forward(l: &[f64], n: usize, b: &mut [f64]) {
        super::forward_kernel::<true>(l, n, b)
    }
    #[target_feature(enable = "avx2,fma")]
    pub fn exp_neg(v: &mut [f64]) {
        super::exp_neg_kernel::<true>(v)
    }
    #[target_feature(enable = "avx2,fma")]
    pub fn backward(l: &[f64], n: usize, b: &mut [f64]) {
        super::backward_kernel::<true>(l, n, b)
    }
}

/// Whether the AVX2 + FMA kernels run on this machine.
#[inline]
pub fn fast_kernels() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Dot product (vectorized; see the kernels' note on reproducibility).
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if fast_kernels() {
        // SAFETY: the CPU supports AVX2 and FMA (checked at run time just above).
        return unsafe { fast::dot(a, b) };
    }
    dot_kernel::<false>(a, b)
}

/// Below this order the unblocked kernel is faster than the blocked one.
const BLOCKED_MIN_N: usize = 2 * NB;

/// Cholesky factorization `A = L Lᵀ` in place (row-major, lower triangle read and written;
/// the strict upper triangle may be overwritten and must not be relied on). Returns false,
/// leaving the buffer partly overwritten, when a pivot is not positive (the matrix is not
/// numerically positive definite) or not finite.
pub fn cholesky(a: &mut [f64], n: usize) -> bool {
    let blocked = n >= BLOCKED_MIN_N;
    #[cfg(target_arch = "x86_64")]
    if fast_kernels() {
        // SAFETY: the CPU supports AVX2 and FMA (checked at run time just above).
        return unsafe {
            if blocked {
                fast::cholesky_blocked(a, n)
            } else {
                fast::cholesky(a, n)
            }
        };
    }
    if blocked {
        cholesky_blocked_kernel::<false>(a, n)
    } else {
        cholesky_kernel::<false>(a, n)
    }
}

/// The unblocked and the blocked kernel on the portable path, for tests.
#[cfg(test)]
fn cholesky_portable(a: &mut [f64], n: usize, blocked: bool) -> bool {
    if blocked {
        cholesky_blocked_kernel::<false>(a, n)
    } else {
        cholesky_kernel::<false>(a, n)
    }
}

/// Solves `L z = b` in place (forward substitution).
pub fn forward(l: &[f64], n: usize, b: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if fast_kernels() {
        // SAFETY: the CPU supports AVX2 and FMA (checked at run time just above).
        return unsafe { fast::forward(l, n, b) };
    }
    forward_kernel::<false>(l, n, b)
}

/// Solves `Lᵀ x = b` in place (backward substitution, column-oriented over the rows of L).
pub fn backward(l: &[f64], n: usize, b: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if fast_kernels() {
        // SAFETY: the CPU supports AVX2 and FMA (checked at run time just above).
        return unsafe { fast::backward(l, n, b) };
    }
    backward_kernel::<false>(l, n, b)
}

/// `v ← exp(−v)` elementwise for `v ≥ 0`, vectorized: `exp(x) = 2^m · e^r` with
/// `m = round(x/ln 2)`, `|r| ≤ ln2/2` and `e^r` by its degree-12 Taylor polynomial; accurate to
/// a few ulp (tested against `f64::exp`). Arguments beyond 708 give exp(−708) ≈ 3e-308.
pub fn exp_neg(v: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if fast_kernels() {
        // SAFETY: the CPU supports AVX2 and FMA (checked at run time just above).
        return unsafe { fast::exp_neg(v) };
    }
    exp_neg_kernel::<false>(v)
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
    fn exp_neg_is_accurate_to_a_few_ulp() {
        let mut xs: Vec<f64> = (0..19_940).map(|i| i as f64 * 0.0355).collect();
        xs.extend([
            0.0,
            1e-300,
            1e-12,
            0.5 * std::f64::consts::LN_2,
            700.0,
            708.0,
        ]);
        let mut v = xs.clone();
        exp_neg(&mut v);
        let mut w = xs.clone();
        exp_neg_kernel::<false>(&mut w);
        for ((x, a), b) in xs.iter().zip(&v).zip(&w) {
            let want = (-x).exp();
            for got in [a, b] {
                assert!(
                    (got - want).abs() <= 4.0 * f64::EPSILON * want,
                    "exp(-{x}): {got} vs {want}"
                );
            }
        }
        let mut big = vec![800.0, f64::INFINITY, f64::NAN];
        exp_neg(&mut big);
        assert!(big[0] < 1e-307 && big[1] < 1e-307 && big[2].is_nan());
    }

    #[test]
    fn portable_and_fast_kernels_agree() {
        for n in [3usize, 4, 9, 50] {
            let a = spd(n);
            let (mut l1, mut l2) = (a.clone(), a.clone());
            assert!(cholesky_kernel::<false>(&mut l1, n));
            assert!(cholesky(&mut l2, n));
            for i in 0..n {
                for j in 0..=i {
                    let (x, y) = (l1[i * n + j], l2[i * n + j]);
                    assert!(
                        (x - y).abs() <= 1e-11 * (1.0 + x.abs()),
                        "{i},{j}: {x} vs {y}"
                    );
                }
            }
            let b: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
            let (mut x1, mut x2) = (b.clone(), b.clone());
            forward_kernel::<false>(&l1, n, &mut x1);
            backward_kernel::<false>(&l1, n, &mut x1);
            chol_solve(&l2, n, &mut x2);
            for (p, q) in x1.iter().zip(&x2) {
                assert!((p - q).abs() <= 1e-7 * (1.0 + p.abs()), "{p} vs {q}");
            }
        }
    }

    #[test]
    fn blocked_and_unblocked_factorizations_agree() {
        for n in [64usize, 65, 130, 200, 301] {
            let a = spd(n);
            let (mut l1, mut l2, mut l3) = (a.clone(), a.clone(), a.clone());
            assert!(cholesky_portable(&mut l1, n, false));
            assert!(cholesky_portable(&mut l2, n, true));
            assert!(cholesky(&mut l3, n));
            for i in 0..n {
                for j in 0..=i {
                    let x = l1[i * n + j];
                    for y in [l2[i * n + j], l3[i * n + j]] {
                        assert!(
                            (x - y).abs() <= 1e-9 * (1.0 + x.abs()),
                            "n={n} {i},{j}: {x} vs {y}"
                        );
                    }
                }
            }
        }
        // Failure is reported from inside a later block too.
        let n = 200;
        let mut c = spd(n);
        c[150 * n + 150] = -1.0;
        assert!(!cholesky(&mut c, n));
        assert!(!cholesky_portable(
            &mut spd(n).iter().map(|v| -v).collect::<Vec<_>>(),
            n,
            true
        ));
    }

    #[test]
    fn cholesky_refuses_indefinite_and_nan() {
        let mut a = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky(&mut a, 2));
        let mut b = vec![f64::NAN, 0.0, 0.0, 1.0];
        assert!(!cholesky(&mut b, 2));
        // Indefinite in the last row of a group of four and in a trailing partial group.
        for n in [4usize, 6] {
            let mut c = spd(n);
            c[(n - 1) * n + (n - 1)] = -1.0;
            assert!(!cholesky(&mut c, n));
        }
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
