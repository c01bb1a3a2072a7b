//! Dense kernels for the Kriging likelihood: Cholesky, triangular solves and a 1-norm
//! condition estimate, on plain `n × n` buffers so the likelihood can reuse its buffers across
//! evaluations and allocate nothing.
//!
//! Storage: a matrix or factor is **column-major lower**, `L_ij` (i ≥ j) at `l[i + j·n]` —
//! the same memory as a row-major upper triangle, so for the symmetric Ψ either reading holds.
//! Column-major because every kernel then runs down contiguous columns: the factorization's
//! inner product broadcasts one entry of a column against 24 contiguous rows of another, and
//! the solves are column sweeps (forward) or contiguous dot products (backward). Only the lower
//! triangle is meaningful; the strict upper triangle is never read (the factorization may
//! overwrite it).

// Every kernel exists in up to three builds, one file each: the baseline target
// (`portable.rs`: the kernels in plain Rust, generic over fused multiply-adds, which the other
// builds compile with FMA where they have no hand-written twin), AVX2 + FMA (`avx2.rs`) and
// AVX-512 (`avx512.rs`), chosen at run time ([`level`]). Their results differ in the last bits (FMA rounds once, the
// AVX-512 factorization groups its sums differently), but on one machine every call takes the
// same path, so fits stay reproducible there.

/// The instruction set the kernels use on this machine: the crate's one SIMD dispatch.
pub use crate::simd::Path as Level;

/// Which build of the kernels runs here ([`crate::simd::path`]: detected once, or chosen by
/// `SPOTLANG_KERNEL`).
#[inline]
pub fn level() -> Level {
    crate::simd::path()
}

/// Whether an AVX2 + FMA (or better) build runs on this machine.
#[inline]
pub fn fast_kernels() -> bool {
    level() != Level::Portable
}

/// `c + a·b`, fused where the kernel was compiled for FMA.
#[inline(always)]
pub(crate) fn madd<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

mod portable;
use portable::*;
pub(crate) use portable::{exp_consts, exp_neg_kernel};
#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
pub(crate) mod avx512;
#[cfg(test)]
mod tests;

/// Rows per register tile of the factorization in each build: 24 rows × 8 columns are 24 of
/// AVX-512's 32 vector registers; AVX2 has 16, so its hand-written tile takes 12 rows and the
/// group's 8 columns in two passes of 4 (12 accumulators, reading packed copies of the rows:
/// `avx2.rs`); the portable build takes 4.
const MR_AVX512: usize = 24;
const MR_AVX2: usize = 12;
const MR_PORTABLE: usize = 4;

/// Runs the build of a kernel that [`level`] picks: `$fast` (AVX2 + FMA), `$f512` (AVX-512),
/// or the portable expression.
macro_rules! dispatch {
    ($fast:expr, $f512:expr, $portable:expr) => {{
        #[cfg(target_arch = "x86_64")]
        match level() {
            // SAFETY: the CPU supports AVX-512F (which implies AVX2 and FMA), checked at run
            // time by `level`.
            Level::Avx512 => return unsafe { $f512 },
            // SAFETY: the CPU supports AVX2 and FMA, checked at run time by `level`.
            Level::Avx2Fma => return unsafe { $fast },
            Level::Portable => {}
        }
        $portable
    }};
}

/// Dot product (vectorized; see the kernels' note on reproducibility).
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    dispatch!(
        avx2::dot(a, b),
        avx512::dot512(a, b),
        dot_kernel::<false>(a, b)
    )
}

/// `out[i] = dot(row i of m, v)` for the n rows of the row-major n × n `m`, each with the bits
/// of [`dot`]; four rows go at once, so their sums overlap instead of each row paying a call,
/// a dispatch and a dependent reduction (the re-interpolated variance of a Kriging prediction
/// takes n of them).
pub fn row_dots(m: &[f64], n: usize, v: &[f64], out: &mut [f64]) {
    dispatch!(
        avx2::row_dots(m, n, v, out),
        avx512::row_dots512(m, n, v, out),
        row_dots_kernel::<false>(m, n, v, out)
    );
}

/// The entries [`weighted_row_sums`] may read beyond its last row (the vector paths load four
/// columns at a time; what lies beyond a row's `w.len()` is loaded and ignored).
pub const ROW_SUMS_SLACK: usize = 4;

/// `out[p] = Σ_l w_l · rows[p · width + l]` over l < `w.len()` ≤ `width` in order, for the
/// rows of `rows`, which holds [`ROW_SUMS_SLACK`] entries beyond the last row: the GP's r²
/// of every pair of points from their per-dimension squared distances. Each product is
/// rounded before its addition (no fused multiply-add), so every path gives the bits of the
/// scalar loop; the vector paths take four rows at once, one per lane.
pub fn weighted_row_sums(rows: &[f64], width: usize, w: &[f64], out: &mut [f64]) {
    assert!(
        w.len() <= width && rows.len() >= out.len() * width + ROW_SUMS_SLACK,
        "bad shapes"
    );
    dispatch!(
        avx2::weighted_row_sums(rows, width, w, out),
        avx2::weighted_row_sums(rows, width, w, out),
        weighted_row_sums_kernel(rows, width, w, out)
    );
}

/// Cholesky factorization `A = L Lᵀ` in place (column-major lower triangle read and written;
/// the strict upper triangle may be overwritten and must not be relied on). Returns false,
/// leaving the buffer partly overwritten, when a pivot is not positive (the matrix is not
/// numerically positive definite) or not finite.
pub fn cholesky(a: &mut [f64], n: usize) -> bool {
    dispatch!(
        avx2::cholesky(a, n),
        avx512::cholesky512(a, n),
        cholesky_kernel::<false, MR_PORTABLE, HAND_NONE>(a, n)
    )
}

/// The AVX2 build of [`cholesky`] before its hand-written tile (the same bits, slower), for
/// the benchmark's comparison; `None` where the CPU lacks AVX2 or FMA.
#[doc(hidden)]
pub fn cholesky_former_avx2(a: &mut [f64], n: usize) -> Option<bool> {
    #[cfg(target_arch = "x86_64")]
    if Level::Avx2Fma.supported() {
        // SAFETY: AVX2 and FMA were detected just above.
        return Some(unsafe { avx2::cholesky_portable_tiles(a, n) });
    }
    let _ = (a, n);
    None
}

/// The AVX2 build of [`cholesky`] before its packed panels (the hand-written tile on the
/// column-major buffer; the same bits, slower), for the benchmark's comparison; `None` where the
/// CPU lacks AVX2 or FMA.
#[doc(hidden)]
pub fn cholesky_unpacked_avx2(a: &mut [f64], n: usize) -> Option<bool> {
    #[cfg(target_arch = "x86_64")]
    if Level::Avx2Fma.supported() {
        // SAFETY: AVX2 and FMA were detected just above.
        return Some(unsafe { avx2::cholesky_unpacked(a, n) });
    }
    let _ = (a, n);
    None
}

/// The AVX2 build of [`chol_inverse`] before its blocked columns of L⁻¹ and vectorized
/// reductions (one forward sweep per four columns, then the portable dot products; the same
/// bits, slower), for the benchmark's comparison; `None` where the CPU lacks AVX2 or FMA.
#[doc(hidden)]
pub fn chol_inverse_former_avx2(
    l: &[f64],
    n: usize,
    out: &mut [f64],
    work: &mut [f64],
) -> Option<()> {
    #[cfg(target_arch = "x86_64")]
    if Level::Avx2Fma.supported() {
        assert!(out.len() >= n * n, "buffers too small");
        // SAFETY: AVX2 and FMA were detected just above.
        unsafe {
            avx2::factor_inverse_reference(l, n, work);
            avx2::inverse_from_factor_inverse_reference(n, out, &work[..n * n]);
        }
        return Some(());
    }
    let _ = (l, n, out, work);
    None
}

/// The portable build of [`cholesky`], for tests.
#[cfg(test)]
fn cholesky_portable(a: &mut [f64], n: usize) -> bool {
    cholesky_kernel::<false, MR_PORTABLE, HAND_NONE>(a, n)
}

/// Solves `L z = b` in place (forward substitution, a sweep down the columns of L).
pub fn forward(l: &[f64], n: usize, b: &mut [f64]) {
    dispatch!(
        avx2::forward(l, n, b),
        avx512::forward512(l, n, b),
        forward_kernel::<false>(l, n, b)
    );
}

/// [`forward`] for two right-hand sides at once (one pass over L instead of two); each result
/// has the same bits as [`forward`] would give it.
pub fn forward2(l: &[f64], n: usize, b1: &mut [f64], b2: &mut [f64]) {
    dispatch!(
        avx2::forward2(l, n, b1, b2),
        avx512::forward2_512(l, n, b1, b2),
        forward2_kernel::<false>(l, n, b1, b2)
    );
}

/// Solves `Lᵀ x = b` in place (backward substitution, a contiguous dot product per column).
pub fn backward(l: &[f64], n: usize, b: &mut [f64]) {
    dispatch!(
        avx2::backward(l, n, b),
        avx512::backward512(l, n, b),
        backward_kernel::<false>(l, n, b)
    );
}

/// `v ← exp(−v)` elementwise for `v ≥ 0`, vectorized: `exp(x) = 2^m · e^r` with
/// `m = round(x/ln 2)`, `|r| ≤ ln2/2` and `e^r` by its degree-12 Taylor polynomial; accurate to
/// a few ulp (tested against `f64::exp`). Arguments beyond 708 give exp(−708) ≈ 3e-308.
pub fn exp_neg(v: &mut [f64]) {
    dispatch!(
        avx2::exp_neg(v),
        avx512::exp_neg512(v),
        exp_neg_kernel::<false>(v)
    );
}

/// Solves `(L Lᵀ) x = b` in place.
pub fn chol_solve(l: &[f64], n: usize, b: &mut [f64]) {
    forward(l, n, b);
    backward(l, n, b);
}

/// `(L Lᵀ)⁻¹` into `out` (n × n, column-major; the lower triangle only, the strict upper one
/// left as it was): `Z = L⁻¹` column by column, each a forward sweep that starts at its own
/// column (the entries above are zero), then `out_ij = Σ_{m ≥ i} Z_mi Z_mj` for i ≥ j, a
/// contiguous dot product of two columns of Z. About n³/3 multiply-adds where n solves
/// against L (forward and backward) take n³: the GP's MAP gradient needs the whole inverse at
/// every evaluation. `work` holds Z (n × n).
pub fn chol_inverse(l: &[f64], n: usize, out: &mut [f64], work: &mut [f64]) {
    dispatch!(
        avx2::chol_inverse(l, n, out, work),
        avx512::chol_inverse512(l, n, out, work),
        chol_inverse_kernel::<false>(l, n, out, work)
    );
}

/// `Z = L⁻¹` into `z` (n × n, column-major lower, zeros above the diagonal): the first half
/// of [`chol_inverse`], for a GP that predicts by products with Z ([`lower_mul`]).
pub fn factor_inverse(l: &[f64], n: usize, z: &mut [f64]) {
    dispatch!(
        avx2::factor_inverse(l, n, z),
        avx512::factor_inverse512(l, n, z),
        factor_inverse_kernel::<false>(l, n, z)
    );
}

/// `Z = L⁻¹` in [`lower_mul`]'s layout: each column padded with zeros to `stride` rows, the
/// smallest multiple of [`LOWER_MUL_ROWS`] ≥ n. Returns Z and the stride.
pub fn padded_factor_inverse(l: &[f64], n: usize) -> (Vec<f64>, usize) {
    let stride = n.div_ceil(LOWER_MUL_ROWS) * LOWER_MUL_ROWS;
    let mut z = vec![0.0; n * n];
    factor_inverse(l, n, &mut z);
    let mut padded = vec![0.0; stride * n];
    for (dst, src) in padded.chunks_mut(stride).zip(z.chunks(n)) {
        dst[..n].copy_from_slice(src);
    }
    (padded, stride)
}

/// The rows a block of [`lower_mul`] computes for one vector (for `R` vectors, `32 / R`):
/// 32 running sums, eight AVX2 registers, enough independent chains to keep both FMA units
/// busy. A padded Z's stride must be a multiple of it.
pub const LOWER_MUL_ROWS: usize = 32;

/// `out[r] = Z k[r]` for `R` vectors (any count; the blocks are sized for 1, 2, 3–4 and
/// more) in one pass over a lower-triangular Z (the first n entries of each `out[r]`):
/// `Z_ij` at `z[i + j·stride]`, zeros above the diagonal, `stride` ≥ n a multiple of
/// [`LOWER_MUL_ROWS`] (the padding rows never reach `out`).
///
/// Entry i is `Σ_{j ≤ i} Z_ij k_j` accumulated in order of j, fused where the build has FMA,
/// so a vector's product has the same bits whatever `R` it came with. It replaces a forward
/// solve `L v = k` when Z = L⁻¹ is at hand: the same n²/2 multiply-adds, without the solve's
/// chain of divisions and of updates from one column to the next, each block of rows
/// independent, and Z, which streams from the second-level cache at the sizes the GP meets,
/// loaded once for all `R` vectors. At n = 120 a vector took 0.45 µs four at a time, 0.64 µs
/// two at a time, and 0.85 µs by a forward solve two at a time, all in one run (`cargo bench
/// --bench gp`, AMD EPYC, AVX2 path).
pub fn lower_mul<const R: usize>(
    z: &[f64],
    stride: usize,
    n: usize,
    k: [&[f64]; R],
    out: [&mut [f64]; R],
) {
    dispatch!(
        avx2::lower_mul(z, stride, n, k, out),
        avx512::lower_mul512(z, stride, n, k, out),
        match R {
            1 => lower_mul_kernel::<false, R, LOWER_MUL_ROWS>(z, stride, n, k, out),
            2 => lower_mul_kernel::<false, R, { LOWER_MUL_ROWS / 2 }>(z, stride, n, k, out),
            3 | 4 => lower_mul_kernel::<false, R, { LOWER_MUL_ROWS / 4 }>(z, stride, n, k, out),
            _ => lower_mul_kernel::<false, R, { LOWER_MUL_ROWS / 8 }>(z, stride, n, k, out),
        }
    );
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
