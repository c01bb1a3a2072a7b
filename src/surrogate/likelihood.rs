//! SPOT's `krigingLikelihood`: the concentrated negative log-likelihood of ordinary Kriging
//! with a Gaussian kernel and an optional nugget, with the reference's penalty ladder
//! (SPOT's `buildKriging`).
//!
//! `NegLnLike = n·ln σ̂² + ln|Ψ|` with `μ̂ = 1ᵀΨ⁻¹y / 1ᵀΨ⁻¹1`, `σ̂² = (y − 1μ̂)ᵀΨ⁻¹(y − 1μ̂)/n`.
//!
//! How it is computed (same values, different route from R's explicit inverse):
//! - one Cholesky factor `Ψ = L Lᵀ` and two forward solves in one sweep over L, `u₁ = L⁻¹1`,
//!   `u_y = L⁻¹y`; then
//!   `1ᵀΨ⁻¹1 = |u₁|²`, `1ᵀΨ⁻¹y = u₁·u_y`, `σ̂² = |u_y − μ̂u₁|²/n`. No n×n inverse is formed, and
//!   σ̂² is a sum of squares, so SPOT's "σ̂² < 0" branch cannot occur;
//! - the scaled coordinates are laid out once per fit for vectorized distance sums
//!   ([`Distances`]); a likelihood evaluation allocates nothing (it reuses a [`Workspace`]).
//!   With AVX-512 at k = 6 (thread CPU time, loaded 2-core Xeon) one evaluation takes about
//!   37 µs at n = 150 (Ψ 12.5 µs, the factorization 22 µs, solves, log-determinant and the
//!   rest 3 µs) and about 0.22 ms at n = 300 (Ψ 0.05 ms, the factorization 0.16 ms).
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
/// For large n the squared distances are recomputed in every likelihood evaluation rather
/// than stored: the stored tensor (k·n(n−1)/2 doubles, 2.1 MB at n = 300, k = 6) has to stream
/// from beyond L2 each time, while the coordinates stay in L1 and the recomputation
/// vectorizes. Measured (thread CPU time, loaded 2-core AVX-512 Xeon) at n = 300: Ψ in about
/// 0.05 ms recomputed, 0.07 ms stored (AVX-512); 0.14 ms instead of 0.16 ms with the AVX2
/// kernel of the time (the portable kernel compiled for AVX2; the hand-written AVX2 kernel
/// since then builds it in about 0.07 ms, recomputing).
///
/// For small n, and the AVX-512 Ψ only: where the squared distances of every pair fit in
/// [`STORED_MAX_BYTES`] (n ≲ 200 at k = 6, so they stay in L2), they are also stored
/// (`sq`), and read instead of recomputed: one load and one FMA per entry and dimension
/// instead of three operations. At n = 150 Ψ takes about 12.5 µs instead of 14 µs. The values
/// are the same either way (the same differences and squares, rounded the same way), so Ψ
/// keeps its bits (tested).
#[derive(Debug, Clone)]
pub struct Distances {
    pub n: usize,
    pub k: usize,
    pub cols: Vec<f64>,
    pub factor: Vec<bool>,
    /// The squared distances (Hamming on factors) by column j of Ψ, in chunks of eight rows
    /// from j+1 on, each chunk holding its k dimensions' eight values in turn (lanes beyond
    /// n zero); empty where they would not fit in [`STORED_MAX_BYTES`] or AVX-512 is absent.
    sq: Vec<f64>,
}

/// The most bytes the stored squared distances of [`Distances`] may take: half of a 2 MB L2.
pub const STORED_MAX_BYTES: usize = 1 << 20;

impl Distances {
    /// `xs`: n rows of k scaled coordinates (row-major).
    pub fn new(xs: &[f64], n: usize, k: usize, types: &[VarType]) -> Distances {
        let mut cols = vec![0.0; n * k];
        for i in 0..n {
            for l in 0..k {
                cols[l * n + i] = xs[i * k + l];
            }
        }
        let factor: Vec<bool> = (0..k)
            .map(|l| types.get(l) == Some(&VarType::Factor))
            .collect();
        let chunks: usize = (0..n).map(|j| (n - 1 - j).div_ceil(8)).sum();
        let mut sq = Vec::new();
        // (Only the AVX-512 Ψ reads them; `level` is never AVX-512 off x86-64.)
        if linalg::level() == linalg::Level::Avx512 && chunks * 8 * k * 8 <= STORED_MAX_BYTES {
            sq = vec![0.0; chunks * 8 * k];
            let mut off = 0;
            for j in 0..n {
                for r0 in (j + 1..n).step_by(8) {
                    for l in 0..k {
                        let xj = cols[l * n + j];
                        for t in 0..8.min(n - r0) {
                            let c = cols[l * n + r0 + t];
                            sq[off + l * 8 + t] = if factor[l] {
                                f64::from(c != xj)
                            } else {
                                (c - xj) * (c - xj)
                            };
                        }
                    }
                    off += 8 * k;
                }
            }
        }
        Distances {
            n,
            k,
            cols,
            factor,
            sq,
        }
    }
}

/// Reusable buffers of one likelihood evaluation (n² + 5n doubles).
#[derive(Debug, Clone)]
pub struct Workspace {
    /// Ψ, then its Cholesky factor (column-major lower triangle, see [`linalg`]).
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

/// Replicated rows grouped into one (`model.group_replicates`): row i of the fit is the mean
/// of `a_i` evaluations at one configuration. The full data's correlation matrix
/// `C = ZΨZᵀ + λI` (Z the N × n incidence of evaluations to rows) splits into the span of the
/// rows' indicators, where it is `A^½ (Ψ + λA⁻¹) A^½`, and its complement, where it is λI.
/// Hence, with `M = Ψ + λA⁻¹` and ȳ the row means:
/// `(y − 1μ)ᵀC⁻¹(y − 1μ) = (ȳ − 1μ)ᵀM⁻¹(ȳ − 1μ) + SS_w / λ`,
/// `ln|C| = ln|M| + Σ ln a_i + (N − n) ln λ`, μ̂ is the GLS mean of ȳ under M, and
/// `σ̂² = [(ȳ − 1μ̂)ᵀM⁻¹(ȳ − 1μ̂) + SS_w/λ] / N`: SPOT's concentrated likelihood of all N
/// evaluations, computed on the n distinct points (the replicate identities of Binois,
/// Gramacy and Ludkovski, "Practical heteroscedastic Gaussian process modeling for large
/// simulation experiments", JCGS 2018, with one nugget for all rows). The conditioning test
/// is made on M, the matrix actually factorized.
#[derive(Debug, Clone, PartialEq)]
pub struct Groups {
    /// 1 / a_i per row.
    pub inv_reps: Vec<f64>,
    /// N, the evaluations.
    pub total: usize,
    /// Σ_i Σ_r (y_ir − ȳ_i)², the scatter of the replicates about their row means.
    pub ss_within: f64,
    /// Σ ln a_i.
    pub ln_reps: f64,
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

/// Fills `psi` with Ψ for linear-scale θ and λ: the lower triangle and diagonal in
/// column-major order (the storage of [`linalg`]; row-major that is the upper triangle), and
/// the other triangle too when `full` (the factorization reads only the lower one).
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
    match linalg::level() {
        linalg::Level::Avx512 => {
            // SAFETY: the CPU supports AVX-512F (checked at run time by `level`).
            return unsafe { build_psi_avx512(dist, theta, lambda, psi, colsum, full) };
        }
        linalg::Level::Avx2Fma => {
            // SAFETY: the CPU supports AVX2 and FMA (checked at run time by `level`).
            return unsafe { build_psi_avx2(dist, theta, lambda, psi, colsum, full) };
        }
        linalg::Level::Portable => {}
    }
    build_psi_kernel::<false>(dist, theta, lambda, psi, colsum, full)
}

/// [`build_psi`] with AVX2 + FMA intrinsics: per column, 24 rows at a time (six vectors of
/// four, so six exp chains overlap: the Horner chain of 12 dependent fused multiply-adds is
/// what bounds it with fewer), the distance sum, exp, the store and the column sums
/// in registers, the tail of a column masked. Every entry, and ‖Ψ‖₁, has the bits of
/// [`build_psi_kernel`] compiled for FMA (the former AVX2 build, tested): the same fused
/// distance sums, exp with the same roundings as `exp_neg_kernel` (2^m built from the
/// exponent bits and multiplied, as there), and column j's sum kept in the portable kernel's
/// eight partial sums (two vectors, rows alternating by four) reduced in its order.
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
    use std::arch::x86_64::*;
    let (n, k) = (dist.n, dist.k);
    assert!(
        psi.len() >= n * n
            && colsum.len() >= n
            && dist.cols.len() >= n * k
            && dist.factor.len() >= k
            && theta.len() >= k,
        "buffers too small"
    );
    colsum.fill(0.0);
    for j in 0..n {
        // The portable kernel's partial sums s[0..4] and s[4..8].
        let mut s = [_mm256_setzero_pd(); 2];
        let mut r0 = j + 1;
        while r0 + 24 <= n {
            // SAFETY: AVX2 and FMA are enabled here; rows r0..r0+24 ≤ n.
            unsafe { psi_vectors_avx2::<6>(dist, theta, j, r0, 24, psi, colsum, &mut s) };
            r0 += 24;
        }
        let rows = n - r0;
        // SAFETY: as above, rows r0..r0+rows = n.
        unsafe {
            match rows.div_ceil(4) {
                0 => {}
                1 => psi_vectors_avx2::<1>(dist, theta, j, r0, rows, psi, colsum, &mut s),
                2 => psi_vectors_avx2::<2>(dist, theta, j, r0, rows, psi, colsum, &mut s),
                3 => psi_vectors_avx2::<3>(dist, theta, j, r0, rows, psi, colsum, &mut s),
                4 => psi_vectors_avx2::<4>(dist, theta, j, r0, rows, psi, colsum, &mut s),
                5 => psi_vectors_avx2::<5>(dist, theta, j, r0, rows, psi, colsum, &mut s),
                _ => psi_vectors_avx2::<6>(dist, theta, j, r0, rows, psi, colsum, &mut s),
            }
        }
        let mut h = [0.0f64; 4];
        // SAFETY: `h` holds four doubles.
        unsafe { _mm256_storeu_pd(h.as_mut_ptr(), _mm256_add_pd(s[0], s[1])) };
        colsum[j] += (h[0] + h[1]) + (h[2] + h[3]);
        psi[j * n + j] = 1.0 + lambda;
    }
    finish_psi(psi, n, colsum, lambda, full)
}

/// `Q` vectors of four rows of column j of Ψ, rows `r0..r0+rows` (`rows ≤ 4Q`, lanes beyond
/// masked), `r0 − j − 1` a multiple of 8 (so vector q is the column's vector of parity q % 2): the distance sums, exp, the store, the column
/// sums by row and column j's partial sums `s` (vector q of the group into `s[q % 2]`).
///
/// # Safety
/// The CPU must support AVX2 and FMA; `r0 + rows ≤ n`, and the buffers must hold n × n
/// (`psi`), n (`colsum`) and n·k (`dist.cols`) values, with `theta` and `dist.factor`
/// holding k.
#[cfg(target_arch = "x86_64")]
#[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn psi_vectors_avx2<const Q: usize>(
    dist: &Distances,
    theta: &[f64],
    j: usize,
    r0: usize,
    rows: usize,
    psi: &mut [f64],
    colsum: &mut [f64],
    s: &mut [std::arch::x86_64::__m256d; 2],
) {
    use linalg::exp_consts::*;
    use std::arch::x86_64::*;
    let n = dist.n;
    let lane = _mm256_setr_epi64x(0, 1, 2, 3);
    let mut m = [_mm256_setzero_si256(); Q];
    for (q, mq) in m.iter_mut().enumerate() {
        let r = rows.saturating_sub(4 * q).min(4) as i64;
        *mq = _mm256_cmpgt_epi64(_mm256_set1_epi64x(r), lane);
    }
    let full = rows == 4 * Q;
    let one = _mm256_set1_pd(1.0);
    let mut arg = [_mm256_setzero_pd(); Q];
    for (l, &th) in theta.iter().enumerate().take(dist.k) {
        let base = dist.cols.as_ptr().wrapping_add(l * n + r0);
        let xj = _mm256_set1_pd(dist.cols[l * n + j]);
        let t = _mm256_set1_pd(th);
        let factor = dist.factor[l];
        for q in 0..Q {
            // SAFETY: rows r0 + 4q + lane < r0 + rows ≤ n of dimension l < k (all of them
            // when `full`); masked-off lanes are not read.
            let c = unsafe {
                if full {
                    _mm256_loadu_pd(base.wrapping_add(4 * q))
                } else {
                    _mm256_maskload_pd(base.wrapping_add(4 * q), m[q])
                }
            };
            let term = if factor {
                // `!=` is true where either is NaN: the unordered-or-unequal compare.
                _mm256_and_pd(_mm256_cmp_pd::<_CMP_NEQ_UQ>(c, xj), one)
            } else {
                let d = _mm256_sub_pd(c, xj);
                _mm256_mul_pd(d, d)
            };
            arg[q] = _mm256_fmadd_pd(t, term, arg[q]);
        }
    }
    // exp(−arg), each step for all Q vectors before the next (θ and the coordinates are
    // finite, so no argument is NaN). With c = min(arg, 708) and x = −c:
    // fma(x, log2 e, M) = −(c·log2 e) + M and fma(−m, ln2_hi, x) = −(m·ln2_hi) − c exactly.
    let magic = _mm256_set1_pd(MAGIC);
    let mut tv = [_mm256_setzero_pd(); Q];
    let mut mv = [_mm256_setzero_pd(); Q];
    let mut r = [_mm256_setzero_pd(); Q];
    for q in 0..Q {
        let c = _mm256_min_pd(arg[q], _mm256_set1_pd(708.0));
        tv[q] = _mm256_fnmadd_pd(c, _mm256_set1_pd(LOG2E), magic);
        mv[q] = _mm256_sub_pd(tv[q], magic);
        r[q] = _mm256_fnmadd_pd(
            mv[q],
            _mm256_set1_pd(LN2_LO),
            _mm256_fnmsub_pd(mv[q], _mm256_set1_pd(LN2_HI), c),
        );
    }
    let mut p = [_mm256_set1_pd(C[0]); Q];
    for cf in &C[1..] {
        for q in 0..Q {
            p[q] = _mm256_fmadd_pd(p[q], r[q], _mm256_set1_pd(*cf));
        }
    }
    let magic_bits = _mm256_set1_epi64x(MAGIC.to_bits() as i64);
    let bias = _mm256_set1_epi64x(1023);
    for q in 0..Q {
        // 2^m from the bits of t (m in its low bits), as `exp_neg_kernel` builds it.
        let e = _mm256_add_epi64(
            _mm256_sub_epi64(_mm256_castpd_si256(tv[q]), magic_bits),
            bias,
        );
        let pow = _mm256_castsi256_pd(_mm256_slli_epi64::<52>(e));
        let v = _mm256_and_pd(_mm256_mul_pd(p[q], pow), _mm256_castsi256_pd(m[q]));
        let row = r0 + 4 * q;
        // SAFETY: column j, rows row..row+4 masked to < r0 + rows ≤ n, of the n × n buffer,
        // and the same entries of `colsum`; masked-off lanes are not touched.
        unsafe {
            let pp = psi.as_mut_ptr().wrapping_add(j * n + row);
            let cs = colsum.as_mut_ptr().wrapping_add(row);
            if full {
                _mm256_storeu_pd(pp, v);
                _mm256_storeu_pd(cs, _mm256_add_pd(_mm256_loadu_pd(cs), v));
            } else {
                _mm256_maskstore_pd(pp, m[q], v);
                let old = _mm256_maskload_pd(cs, m[q]);
                _mm256_maskstore_pd(cs, m[q], _mm256_add_pd(old, v));
            }
        }
        s[q % 2] = _mm256_add_pd(s[q % 2], v);
    }
}

/// The former AVX2 build of [`build_psi`]: the portable kernel compiled for AVX2 + FMA, the
/// reference [`build_psi_avx2`] matches bit for bit (tested), and the benchmark's baseline.
/// `None` where the CPU lacks AVX2 or FMA.
#[doc(hidden)]
pub fn build_psi_former_avx2(
    dist: &Distances,
    theta: &[f64],
    lambda: f64,
    psi: &mut [f64],
    colsum: &mut [f64],
    full: bool,
) -> Option<f64> {
    #[cfg(target_arch = "x86_64")]
    if linalg::Level::Avx2Fma.supported() {
        // SAFETY: AVX2 and FMA were detected just above.
        return Some(unsafe { build_psi_portable_avx2(dist, theta, lambda, psi, colsum, full) });
    }
    let _ = (dist, theta, lambda, psi, colsum, full);
    None
}

/// The portable [`build_psi_kernel`] compiled for AVX2 + FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn build_psi_portable_avx2(
    dist: &Distances,
    theta: &[f64],
    lambda: f64,
    psi: &mut [f64],
    colsum: &mut [f64],
    full: bool,
) -> f64 {
    build_psi_kernel::<true>(dist, theta, lambda, psi, colsum, full)
}

/// [`build_psi`] with AVX-512 intrinsics: per column, eight rows at a time, the distance sum,
/// exp, the store and the column sums all stay in registers (the tail of a column masked).
/// The entries have the bits of the AVX2 build (the same fused distance sums, and exp is
/// [`linalg::exp_neg`]'s, tested).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn build_psi_avx512(
    dist: &Distances,
    theta: &[f64],
    lambda: f64,
    psi: &mut [f64],
    colsum: &mut [f64],
    full: bool,
) -> f64 {
    let (n, k) = (dist.n, dist.k);
    assert!(
        psi.len() >= n * n && colsum.len() >= n && dist.cols.len() >= n * k && theta.len() >= k,
        "buffers too small"
    );
    colsum.fill(0.0);
    if dist.sq.is_empty() {
        psi_columns::<false>(dist, theta, lambda, psi, colsum);
    } else {
        psi_columns::<true>(dist, theta, lambda, psi, colsum);
    }
    finish_psi(psi, n, colsum, lambda, full)
}

/// The columns of [`build_psi_avx512`], the squared distances recomputed or (`STORED`) read
/// from `dist.sq`.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx512f,avx2,fma")]
fn psi_columns<const STORED: bool>(
    dist: &Distances,
    theta: &[f64],
    lambda: f64,
    psi: &mut [f64],
    colsum: &mut [f64],
) {
    use std::arch::x86_64::*;
    let (n, k) = (dist.n, dist.k);
    assert!(
        !STORED || dist.sq.len() >= (0..n).map(|j| (n - 1 - j).div_ceil(8)).sum::<usize>() * 8 * k,
        "stored distances too short"
    );
    // The offset of the current chunk in `dist.sq`.
    let mut off = 0;
    for j in 0..n {
        let mut s = _mm512_setzero_pd();
        let mut r0 = j + 1;
        // Several vectors at a time while they are full: independent exp chains to overlap
        // (one alone waits on its own latency), the broadcasts shared. Measured best (thread
        // CPU time, n = 150 and 300): four with stored distances, eight without.
        if STORED {
            while r0 + 32 <= n {
                // SAFETY: AVX-512F is enabled for this function; rows r0..r0+32 ≤ n, and
                // chunks off..off+4 of the stored distances exist (asserted above).
                unsafe {
                    psi_vectors::<4, STORED>(dist, theta, j, r0, 32, off, psi, colsum, &mut s);
                };
                r0 += 32;
                off += 4 * 8 * k;
            }
        } else {
            while r0 + 64 <= n {
                // SAFETY: AVX-512F is enabled for this function; rows r0..r0+64 ≤ n.
                unsafe {
                    psi_vectors::<8, STORED>(dist, theta, j, r0, 64, off, psi, colsum, &mut s);
                };
                r0 += 64;
            }
        }
        // The rest of the column in one call, its vectors' exp chains overlapping too.
        let rows = n - r0;
        let o = off;
        // SAFETY: as above, rows r0..r0+rows = n.
        unsafe {
            match rows.div_ceil(8) {
                0 => {}
                1 => psi_vectors::<1, STORED>(dist, theta, j, r0, rows, o, psi, colsum, &mut s),
                2 => psi_vectors::<2, STORED>(dist, theta, j, r0, rows, o, psi, colsum, &mut s),
                3 => psi_vectors::<3, STORED>(dist, theta, j, r0, rows, o, psi, colsum, &mut s),
                4 => psi_vectors::<4, STORED>(dist, theta, j, r0, rows, o, psi, colsum, &mut s),
                5 => psi_vectors::<5, STORED>(dist, theta, j, r0, rows, o, psi, colsum, &mut s),
                6 => psi_vectors::<6, STORED>(dist, theta, j, r0, rows, o, psi, colsum, &mut s),
                7 => psi_vectors::<7, STORED>(dist, theta, j, r0, rows, o, psi, colsum, &mut s),
                _ => psi_vectors::<8, STORED>(dist, theta, j, r0, rows, o, psi, colsum, &mut s),
            }
        }
        off += rows.div_ceil(8) * 8 * k;
        colsum[j] += _mm512_reduce_add_pd(s);
        psi[j * n + j] = 1.0 + lambda;
    }
}

/// `Q` vectors of column j of Ψ, rows `r0..r0+rows` (`rows ≤ 8Q`; lanes beyond masked):
/// the distance sums, exp, the store, and the column sums (`colsum` by row, `s` for column j).
///
/// With `STORED`, the squared distances come from `dist.sq`, chunks from offset `off` on.
///
/// # Safety
/// The CPU must support AVX-512F; `r0 + rows ≤ n`, and the buffers must hold n × n (`psi`),
/// n (`colsum`) and n·k (`dist.cols`) values, with `theta.len() ≥ k`; with `STORED`,
/// `dist.sq` must hold `off + 8k·⌈rows/8⌉` values.
#[cfg(target_arch = "x86_64")]
#[allow(clippy::too_many_arguments)]
#[inline]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn psi_vectors<const Q: usize, const STORED: bool>(
    dist: &Distances,
    theta: &[f64],
    j: usize,
    r0: usize,
    rows: usize,
    off: usize,
    psi: &mut [f64],
    colsum: &mut [f64],
    s: &mut std::arch::x86_64::__m512d,
) {
    use std::arch::x86_64::*;
    let n = dist.n;
    let zero = _mm512_setzero_pd();
    let one = _mm512_set1_pd(1.0);
    let mut m = [0 as __mmask8; Q];
    for (q, mq) in m.iter_mut().enumerate() {
        let r = rows.saturating_sub(8 * q).min(8);
        *mq = ((1u32 << r) - 1) as __mmask8;
    }
    let mut arg = [zero; Q];
    if STORED {
        let k = dist.k;
        let sq = dist.sq.as_ptr().wrapping_add(off);
        for (l, &th) in theta.iter().enumerate().take(k) {
            let t = _mm512_set1_pd(th);
            for (q, a) in arg.iter_mut().enumerate() {
                // SAFETY: chunk q of the column's chunks from `off`, inside `dist.sq` (the
                // caller's contract); a lane beyond n holds 0 and is masked off below.
                let term = unsafe { _mm512_loadu_pd(sq.wrapping_add((q * k + l) * 8)) };
                *a = _mm512_fmadd_pd(t, term, *a);
            }
        }
    }
    for (l, &th) in theta
        .iter()
        .enumerate()
        .take(if STORED { 0 } else { dist.k })
    {
        let base = dist.cols.as_ptr().wrapping_add(l * n + r0);
        let xj = _mm512_set1_pd(dist.cols[l * n + j]);
        let t = _mm512_set1_pd(th);
        let factor = dist.factor[l];
        for q in 0..Q {
            // SAFETY: rows r0 + 8q + lane < r0 + rows ≤ n of dimension l < k; masked-off
            // lanes are not read.
            let c = unsafe { _mm512_maskz_loadu_pd(m[q], base.wrapping_add(8 * q)) };
            let term = if factor {
                // `!=` is true where either is NaN: the unordered-or-unequal compare.
                let ne = _mm512_cmp_pd_mask::<_CMP_NEQ_UQ>(c, xj);
                _mm512_mask_blend_pd(ne, zero, one)
            } else {
                let d = _mm512_sub_pd(c, xj);
                _mm512_mul_pd(d, d)
            };
            arg[q] = _mm512_fmadd_pd(t, term, arg[q]);
        }
    }
    // θ and the coordinates are finite, so no argument is NaN.
    let e = linalg::avx512::exp_neg_pd_many::<Q>(arg);
    for q in 0..Q {
        let v = _mm512_maskz_mov_pd(m[q], e[q]);
        let r = r0 + 8 * q;
        // SAFETY: column j, rows r..r+8 masked to < r0 + rows ≤ n, of the n × n buffer, and
        // the same entries of `colsum`; masked-off lanes are not touched.
        unsafe {
            _mm512_mask_storeu_pd(psi.as_mut_ptr().wrapping_add(j * n + r), m[q], v);
            let cs = colsum.as_mut_ptr().wrapping_add(r);
            _mm512_mask_storeu_pd(cs, m[q], _mm512_add_pd(_mm512_maskz_loadu_pd(m[q], cs), v));
        }
        *s = _mm512_add_pd(*s, v);
    }
}

/// `out[t] = Σ_l θ_l·d_l²` between point `j` and points `r0..r0+M` (`d` Hamming on factors):
/// a fixed-length chunk, so the sum over the dimensions stays in registers.
#[inline(always)]
fn exponent_chunk<const FMA: bool, const M: usize>(
    dist: &Distances,
    theta: &[f64],
    j: usize,
    r0: usize,
    out: &mut [f64; M],
) {
    let n = dist.n;
    *out = [0.0; M];
    for (l, &t) in theta.iter().enumerate().take(dist.k) {
        let col: &[f64; M] = dist.cols[l * n + r0..l * n + r0 + M]
            .try_into()
            .expect("M coordinates");
        let xj = dist.cols[l * n + j];
        if dist.factor[l] {
            for (r, c) in out.iter_mut().zip(col) {
                *r = linalg::madd::<FMA>(t, if *c == xj { 0.0 } else { 1.0 }, *r);
            }
        } else {
            for (r, c) in out.iter_mut().zip(col) {
                let d = c - xj;
                *r = linalg::madd::<FMA>(t, d * d, *r);
            }
        }
    }
}

#[inline(always)]
fn build_psi_kernel<const FMA: bool>(
    dist: &Distances,
    theta: &[f64],
    lambda: f64,
    psi: &mut [f64],
    colsum: &mut [f64],
    full: bool,
) -> f64 {
    const M: usize = 8;
    let n = dist.n;
    colsum.fill(0.0);
    for j in 0..n {
        // Column j below the diagonal: rows j+1..n. Eight partial sums, so the column sum
        // vectorizes (one running sum would be a chain of dependent additions).
        let mut s = [0.0f64; M];
        let col = &mut psi[j * n + j + 1..j * n + n];
        let sums = &mut colsum[j + 1..n];
        let mut chunks = col.chunks_exact_mut(M);
        let mut sum_chunks = sums.chunks_exact_mut(M);
        let mut r0 = j + 1;
        for (c, cs) in (&mut chunks).zip(&mut sum_chunks) {
            let out: &mut [f64; M] = c.try_into().expect("M rows");
            exponent_chunk::<FMA, M>(dist, theta, j, r0, out);
            linalg::exp_neg_kernel::<FMA>(out);
            for t in 0..M {
                cs[t] += out[t];
                s[t] += out[t];
            }
            r0 += M;
        }
        let rest = chunks.into_remainder();
        for (t, (v, cs)) in rest.iter_mut().zip(sum_chunks.into_remainder()).enumerate() {
            let mut one = [0.0f64; 1];
            exponent_chunk::<FMA, 1>(dist, theta, j, r0 + t, &mut one);
            linalg::exp_neg_kernel::<FMA>(&mut one);
            *v = one[0];
            *cs += one[0];
            s[t] += one[0];
        }
        colsum[j] += ((s[0] + s[4]) + (s[1] + s[5])) + ((s[2] + s[6]) + (s[3] + s[7]));
        psi[j * n + j] = 1.0 + lambda;
    }
    finish_psi(psi, n, colsum, lambda, full)
}

/// The other triangle where asked for, and ‖Ψ‖₁ from the column sums.
fn finish_psi(psi: &mut [f64], n: usize, colsum: &[f64], lambda: f64, full: bool) -> f64 {
    if full {
        for j in 0..n {
            for i in j + 1..n {
                psi[i * n + j] = psi[j * n + i];
            }
        }
    }
    let mut norm = 0.0f64;
    for c in colsum {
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
    evaluate_grouped(dist, y, params, use_lambda, penval, None, ws)
}

/// Puts `1 + λ / a_j` on Ψ's diagonal (built with `1 + λ`) and returns ‖Ψ‖₁ anew, as
/// [`build_psi`] sums it (the off-diagonal column sums are in `colsum`).
fn group_diagonal(psi: &mut [f64], colsum: &[f64], n: usize, lambda: f64, g: &Groups) -> f64 {
    let mut norm = 0.0f64;
    for j in 0..n {
        let d = lambda * g.inv_reps[j];
        psi[j * n + j] = 1.0 + d;
        norm = norm.max(colsum[j] + 1.0 + d);
    }
    norm
}

/// [`evaluate`] on grouped rows (`groups`, see [`Groups`]); `None` is [`evaluate`]. `y` holds
/// the row means, `penval` is that of all N evaluations. With groups, `sigma2` and
/// `neg_ln_like` are those of the N evaluations; `ws.uy` holds `L⁻¹(ȳ − 1μ̂)` of M = L Lᵀ.
pub fn evaluate_grouped(
    dist: &Distances,
    y: &[f64],
    params: &[f64],
    use_lambda: bool,
    penval: f64,
    groups: Option<&Groups>,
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
    let mut norm1 = build_psi(dist, theta, lambda, &mut ws.psi, &mut ws.colsum, false);
    // The smallest addition to Ψ's diagonal: λ, or λ / max a_i with groups.
    let mut lambda_min = lambda;
    if let Some(g) = groups {
        norm1 = group_diagonal(&mut ws.psi, &ws.colsum, n, lambda, g);
        lambda_min = lambda * g.inv_reps.iter().copied().fold(1.0, f64::min);
    }
    if !linalg::cholesky(&mut ws.psi, n) {
        // Rebuild Ψ (the failed factorization overwrote it) and follow R's order: rcond first.
        build_psi(dist, theta, lambda, &mut ws.psi, &mut ws.colsum, true);
        if let Some(g) = groups {
            group_diagonal(&mut ws.psi, &ws.colsum, n, lambda, g);
        }
        let m = nalgebra::DMatrix::from_row_slice(n, n, &ws.psi);
        let lu = m.clone().lu();
        let mut rcond = 0.0;
        if lu.is_invertible() {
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
        } else {
            rcond = 0.0;
        }
        if rcond < 1e-10 {
            return pen(penval - rcond.log10(), Penalty::IllConditioned, rcond);
        }
        let eig = m.symmetric_eigenvalues().min();
        return pen(penval - eig.log10(), Penalty::NotPositiveDefinite, rcond);
    }
    let l = &ws.psi;
    let mut rcond = rcond_lower_bound(n, lambda_min, norm1);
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
    ws.uy.copy_from_slice(y);
    linalg::forward2(l, n, &mut ws.u1, &mut ws.uy);
    let psisum = linalg::dot(&ws.u1, &ws.u1);
    if psisum == 0.0 {
        return pen(penval, Penalty::ZeroSum, rcond);
    }
    let mu = linalg::dot(&ws.u1, &ws.uy) / psisum;
    if !mu.is_finite() {
        return pen(penval, Penalty::BadMu, rcond);
    }
    for (z, u) in ws.uy.iter_mut().zip(&ws.u1) {
        *z -= mu * u;
    }
    let (sigma2, nll) = match groups {
        None => {
            let sigma2 = linalg::dot(&ws.uy, &ws.uy) / n as f64;
            (sigma2, n as f64 * sigma2.ln() + ln_det)
        }
        Some(g) => {
            let total = g.total as f64;
            let sigma2 = (linalg::dot(&ws.uy, &ws.uy) + g.ss_within / lambda) / total;
            let ln_det = ln_det + g.ln_reps + (total - n as f64) * lambda.ln();
            (sigma2, total * sigma2.ln() + ln_det)
        }
    };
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_build_fills_the_same_psi() {
        // 70: full eight-vector steps of the AVX-512 build without stored distances.
        for n in [37usize, 70] {
            every_build_fills_the_same_psi_at(n);
        }
    }

    fn every_build_fills_the_same_psi_at(n: usize) {
        let k = 3;
        let xs: Vec<f64> = (0..n * k)
            .map(|i| ((i * 7919) % 101) as f64 / 100.0)
            .collect();
        let types = [VarType::Numeric, VarType::Factor, VarType::Numeric];
        let dist = Distances::new(&xs, n, k, &types);
        let theta = [0.7, 2.0, 13.0];
        let (mut a, mut b) = (vec![0.0; n * n], vec![0.0; n * n]);
        let (mut ca, mut cb) = (vec![0.0; n], vec![0.0; n]);
        let na = build_psi(&dist, &theta, 1e-3, &mut a, &mut ca, true);
        let nb = if linalg::fast_kernels() {
            build_psi_kernel::<true>(&dist, &theta, 1e-3, &mut b, &mut cb, true)
        } else {
            build_psi_kernel::<false>(&dist, &theta, 1e-3, &mut b, &mut cb, true)
        };
        // The entries bit for bit (same arguments, same exp); the column sums only to
        // round-off (summed in another order).
        assert_eq!(a, b);
        assert!((na - nb).abs() <= 1e-13 * na);
        // The AVX-512 build with the squared distances recomputed instead of stored (as for
        // large n) gives the same bits too.
        let mut recomputed = dist.clone();
        recomputed.sq = Vec::new();
        let (mut c, mut cc) = (vec![0.0; n * n], vec![0.0; n]);
        let nc = build_psi(&recomputed, &theta, 1e-3, &mut c, &mut cc, true);
        assert_eq!(a, c);
        assert_eq!(na.to_bits(), nc.to_bits());
        // The hand-written AVX2 build: the bits of the former one (the portable kernel
        // compiled for AVX2 + FMA), the norm included, at every column length mod 24.
        #[cfg(target_arch = "x86_64")]
        if linalg::Level::Avx2Fma.supported() {
            let (mut d, mut cd) = (vec![0.0; n * n], vec![0.0; n]);
            let (mut e, mut ce) = (vec![0.0; n * n], vec![0.0; n]);
            // SAFETY: AVX2 and FMA were detected just above.
            let nd = unsafe { build_psi_avx2(&dist, &theta, 1e-3, &mut d, &mut cd, true) };
            let ne = build_psi_former_avx2(&dist, &theta, 1e-3, &mut e, &mut ce, true);
            assert_eq!(d, e);
            assert_eq!(cd, ce);
            assert_eq!(Some(nd.to_bits()), ne.map(f64::to_bits));
            if linalg::fast_kernels() {
                assert_eq!(d, a, "the AVX2 and AVX-512 builds agree");
            }
        }
        for i in 0..n {
            for j in 0..n {
                let mut d = 0.0;
                for l in 0..k {
                    let (u, v) = (xs[i * k + l], xs[j * k + l]);
                    d += theta[l]
                        * if l == 1 {
                            f64::from(u != v)
                        } else {
                            (u - v) * (u - v)
                        };
                }
                let want = if i == j { 1.0 + 1e-3 } else { (-d).exp() };
                // exp's few ulp, plus the argument's round-off (a few ulp of d), times d.
                let tol = (4.0 + 4.0 * d) * f64::EPSILON * want;
                assert!((a[i * n + j] - want).abs() <= tol, "{i},{j}");
            }
        }
    }
}
