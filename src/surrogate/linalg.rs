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

// Every kernel exists in up to three builds: the baseline target, AVX2 + FMA, and AVX-512,
// chosen at run time ([`level`]). Their results differ in the last bits (FMA rounds once, the
// AVX-512 factorization groups its sums differently), but on one machine every call takes the
// same path, so fits stay reproducible there.

/// The instruction set the kernels use on this machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    Portable,
    Avx2,
    Avx512,
}

/// Which build of the kernels runs here (detected once by the standard library, then cached).
#[inline]
pub fn level() -> Level {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            return Level::Avx512;
        }
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            return Level::Avx2;
        }
    }
    Level::Portable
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

/// Columns per step of the factorization (a column group).
const W: usize = 8;

/// Whether a pivot (before its square root) lets the factorization go on.
#[inline(always)]
fn pivot_ok(d: f64) -> bool {
    d > 0.0 && d != f64::INFINITY
}

/// Factors the `w × w` diagonal block of the group at column `j` in place (its earlier columns
/// already subtracted), right-looking; fills `inv` with the reciprocals of its diagonal and
/// `blk[c][q]` with `L[j+q][j+c]` (the block, for the in-register solves below it).
#[inline(always)]
fn factor_diagonal_block<const FMA: bool>(
    a: &mut [f64],
    n: usize,
    j: usize,
    w: usize,
    inv: &mut [f64; W],
    blk: &mut [[f64; W]; W],
) -> bool {
    for (c, inv_c) in inv.iter_mut().enumerate().take(w) {
        let jc = j + c;
        let d = a[jc + jc * n];
        if !pivot_ok(d) {
            return false;
        }
        let s = d.sqrt();
        a[jc + jc * n] = s;
        let r = 1.0 / s;
        *inv_c = r;
        for q in c + 1..w {
            a[j + q + jc * n] *= r;
        }
        for q2 in c + 1..w {
            let f = a[j + q2 + jc * n];
            for q in q2..w {
                let v = a[j + q + (j + q2) * n];
                a[j + q + (j + q2) * n] = madd::<FMA>(-a[j + q + jc * n], f, v);
            }
        }
    }
    for c in 0..w {
        for q in 0..w {
            blk[c][q] = if q >= c { a[j + q + (j + c) * n] } else { 0.0 };
        }
    }
    true
}

/// One tile of the factorization, rows `i..i+rows` (`rows ≤ MR`) of the group's `W` columns
/// at `j`: subtracts `Σ_{p<k} L[i.., p] · L[j.., p]` (the left-looking update, accumulated in
/// registers; `k` is `j`, or 0 for none), then, with `solve`, divides by the group's diagonal
/// block (`X ← X·L_jj⁻ᵀ`) before storing. The inner loop loads `MR` contiguous rows of column p once and uses them
/// for all `W` columns.
// Index loops over the tile's rows and columns read as the algebra does and unroll into
// registers.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn tile<const FMA: bool, const MR: usize, const FULL: bool>(
    a: &mut [f64],
    n: usize,
    i: usize,
    rows: usize,
    j: usize,
    k: usize,
    solve: Option<(&[f64; W], &[[f64; W]; W])>,
) {
    let mut acc = [[0.0f64; MR]; W];
    for p in 0..k {
        let col = &a[p * n..p * n + n];
        let mut pad = [0.0f64; MR];
        let av: &[f64; MR] = if FULL {
            col[i..i + MR].try_into().expect("MR rows")
        } else {
            pad[..rows].copy_from_slice(&col[i..i + rows]);
            &pad
        };
        let bv: &[f64; W] = col[j..j + W].try_into().expect("W columns");
        for c in 0..W {
            let f = bv[c];
            for r in 0..MR {
                acc[c][r] = madd::<FMA>(av[r], f, acc[c][r]);
            }
        }
    }
    let mut x = [[0.0f64; MR]; W];
    for c in 0..W {
        let col = &a[(j + c) * n + i..(j + c) * n + i + rows];
        for r in 0..rows {
            x[c][r] = col[r] - acc[c][r];
        }
    }
    if let Some((inv, blk)) = solve {
        for c in 0..W {
            for r in 0..MR {
                x[c][r] *= inv[c];
            }
            for q in c + 1..W {
                let f = blk[c][q];
                for r in 0..MR {
                    x[q][r] = madd::<FMA>(-x[c][r], f, x[q][r]);
                }
            }
        }
    }
    for c in 0..W {
        let col = &mut a[(j + c) * n + i..(j + c) * n + i + rows];
        col.copy_from_slice(&x[c][..rows]);
    }
}

/// The last, narrower group (`w < W` columns, `w` rows): its diagonal block's update, entry by
/// entry.
#[inline(always)]
fn last_group_update<const FMA: bool>(a: &mut [f64], n: usize, j: usize, w: usize) {
    for c in 0..w {
        for r in c..w {
            let mut s = 0.0;
            for p in 0..j {
                s = madd::<FMA>(a[j + r + p * n], a[j + c + p * n], s);
            }
            a[j + r + (j + c) * n] -= s;
        }
    }
}

/// Left-looking Cholesky by groups of `W` columns: each group first receives all earlier
/// columns' contributions in `MR × W` register tiles (where nearly all of the n³/3 flops go,
/// with a long inner loop and one store per entry), then its diagonal block is factored and
/// the rows below are solved against it while still in registers.
///
/// `X512` (set only in the AVX-512 build) swaps in the hand-written AVX-512 tile: the portable
/// tile's 24 × 8 accumulators are not kept in registers by the compiler.
#[inline(always)]
fn cholesky_kernel<const FMA: bool, const MR: usize, const X512: bool>(
    a: &mut [f64],
    n: usize,
) -> bool {
    assert!(a.len() >= n * n, "buffer smaller than n²");
    let mut inv = [0.0f64; W];
    let mut blk = [[0.0f64; W]; W];
    let mut j = 0;
    while j < n {
        let w = W.min(n - j);
        if w < W {
            #[cfg(target_arch = "x86_64")]
            if X512 {
                x512_tile(a, n, j, w, j, w, j, None);
                return factor_diagonal_block::<FMA>(a, n, j, w, &mut inv, &mut blk);
            }
            last_group_update::<FMA>(a, n, j, w);
            return factor_diagonal_block::<FMA>(a, n, j, w, &mut inv, &mut blk);
        }
        // The diagonal block (and, where a tile is taller, the rows after it that share its
        // tile), updated before the block is factored, then solved.
        let head = W.max(MR).min(n - j);
        let mut i = j;
        while i < j + head {
            let r = MR.min(j + head - i);
            any_tile::<FMA, MR, X512>(a, n, i, r, j, j, None);
            i += r;
        }
        if !any_factor_block::<FMA, X512>(a, n, j, &mut inv, &mut blk) {
            return false;
        }
        let mut i = j + W;
        while i < j + head {
            // Already updated: the solve alone (no earlier columns to subtract).
            let r = MR.min(j + head - i);
            any_tile::<FMA, MR, X512>(a, n, i, r, j, 0, Some((&inv, &blk)));
            i += r;
        }
        let mut i = j + head;
        while i < n {
            let r = MR.min(n - i);
            any_tile::<FMA, MR, X512>(a, n, i, r, j, j, Some((&inv, &blk)));
            i += r;
        }
        j += W;
    }
    true
}

/// [`factor_diagonal_block`] of a full group, or in the AVX-512 build its in-register twin
/// (same operations, same order, so the same bits).
#[inline(always)]
fn any_factor_block<const FMA: bool, const X512: bool>(
    a: &mut [f64],
    n: usize,
    j: usize,
    inv: &mut [f64; W],
    blk: &mut [[f64; W]; W],
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if X512 {
        assert!(j + W <= n && a.len() >= n * n, "block out of range");
        // SAFETY: only the AVX-512 build (`fast::cholesky512`, run only where `level`
        // detected AVX-512F) calls this; the assertion keeps the block's rows and columns
        // j..j+W inside the n × n buffer.
        return unsafe { avx512::factor_block(a.as_mut_ptr(), n, j, inv, blk) };
    }
    factor_diagonal_block::<FMA>(a, n, j, W, inv, blk)
}

/// [`tile`], or in the AVX-512 build its hand-written twin (same operations, same order).
#[inline(always)]
fn any_tile<const FMA: bool, const MR: usize, const X512: bool>(
    a: &mut [f64],
    n: usize,
    i: usize,
    rows: usize,
    j: usize,
    k: usize,
    solve: Option<(&[f64; W], &[[f64; W]; W])>,
) {
    #[cfg(target_arch = "x86_64")]
    if X512 {
        x512_tile(a, n, i, rows, j, W, k, solve);
        return;
    }
    if rows == MR {
        tile::<FMA, MR, true>(a, n, i, rows, j, k, solve);
    } else {
        tile::<FMA, MR, false>(a, n, i, rows, j, k, solve);
    }
}

/// The AVX-512 tile for `rows` rows and the first `cols` columns of the group at `j`, with
/// as many vectors as the rows need (a short last tile computes no empty vectors).
#[cfg(target_arch = "x86_64")]
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn x512_tile(
    a: &mut [f64],
    n: usize,
    i: usize,
    rows: usize,
    j: usize,
    cols: usize,
    k: usize,
    solve: Option<(&[f64; W], &[[f64; W]; W])>,
) {
    assert!(
        a.len() >= n * n
            && i + rows <= n
            && rows <= avx512::MR
            && j + cols <= n
            && cols <= W
            && k <= j
            && (k == 0 || (k - 1) * n + j + W <= n * n),
        "tile out of range"
    );
    let p = a.as_mut_ptr();
    // SAFETY: only the AVX-512 build (`fast::cholesky512`, run only where `level` detected
    // AVX-512F) calls this; the assertion keeps every row, column and earlier column the
    // tile touches inside the n × n buffer.
    unsafe {
        match rows.div_ceil(8) {
            0 => {}
            1 => avx512::tile::<1>(p, n, i, rows, j, cols, k, solve),
            2 => avx512::tile::<2>(p, n, i, rows, j, cols, k, solve),
            _ => avx512::tile::<3>(p, n, i, rows, j, cols, k, solve),
        }
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx512 {
    use super::W;
    use std::arch::x86_64::*;

    /// Rows of a tile: three vectors of eight.
    pub const MR: usize = 24;
    /// How many columns ahead the tile prefetches.
    const PREFETCH: usize = 16;

    /// `exp(−v)` on eight lanes with the bits of `exp_neg_kernel::<true>` (tested): the same
    /// roundings, in fewer instructions. `NAN = false` drops the NaN check (a NaN lane then
    /// gives exp(−708)), for callers whose arguments cannot be NaN.
    #[inline]
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub fn exp_neg_pd<const NAN: bool>(v: __m512d) -> __m512d {
        use super::exp_consts::*;
        // `min` returns its second operand where the first is NaN, as `f64::min` does here.
        let c = _mm512_min_pd(v, _mm512_set1_pd(708.0));
        // With x = −c: fma(x, log2 e, M) = −(c·log2 e) + M, and fma(−m, ln2_hi, x) =
        // −(m·ln2_hi) − c, exactly (rounding to nearest is symmetric), so no negation.
        let magic = _mm512_set1_pd(MAGIC);
        let t = _mm512_fnmadd_pd(c, _mm512_set1_pd(LOG2E), magic);
        let m = _mm512_sub_pd(t, magic);
        let r = _mm512_fnmadd_pd(
            m,
            _mm512_set1_pd(LN2_LO),
            _mm512_fnmsub_pd(m, _mm512_set1_pd(LN2_HI), c),
        );
        let mut p = _mm512_set1_pd(C[0]);
        for c in &C[1..] {
            p = _mm512_fmadd_pd(p, r, _mm512_set1_pd(*c));
        }
        // p·2^m: m is an integer in [−1022, 0] here, so the scaling is exact, as the
        // multiplication by the constructed power of two in the scalar kernel.
        let y = _mm512_scalef_pd(p, m);
        if NAN {
            let nan = _mm512_cmp_pd_mask::<_CMP_UNORD_Q>(v, v);
            _mm512_mask_blend_pd(nan, y, _mm512_set1_pd(f64::NAN))
        } else {
            y
        }
    }

    /// [`exp_neg_pd`] (`NAN = false`) on `Q` vectors at once, each step done for all of them
    /// before the next (the same operations on every lane, so the same bits).
    #[inline]
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub fn exp_neg_pd_many<const Q: usize>(v: [__m512d; Q]) -> [__m512d; Q] {
        use super::exp_consts::*;
        let magic = _mm512_set1_pd(MAGIC);
        let c = v.map(|x| _mm512_min_pd(x, _mm512_set1_pd(708.0)));
        let mut m = [_mm512_setzero_pd(); Q];
        let mut r = [_mm512_setzero_pd(); Q];
        for q in 0..Q {
            let t = _mm512_fnmadd_pd(c[q], _mm512_set1_pd(LOG2E), magic);
            m[q] = _mm512_sub_pd(t, magic);
        }
        for q in 0..Q {
            r[q] = _mm512_fnmadd_pd(
                m[q],
                _mm512_set1_pd(LN2_LO),
                _mm512_fnmsub_pd(m[q], _mm512_set1_pd(LN2_HI), c[q]),
            );
        }
        let mut p = [_mm512_set1_pd(C[0]); Q];
        for cf in &C[1..] {
            for q in 0..Q {
                p[q] = _mm512_fmadd_pd(p[q], r[q], _mm512_set1_pd(*cf));
            }
        }
        let mut y = [_mm512_setzero_pd(); Q];
        for q in 0..Q {
            y[q] = _mm512_scalef_pd(p[q], m[q]);
        }
        y
    }

    /// [`super::exp_neg`] on a slice, eight lanes at a time (the tail masked).
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub fn exp_neg_slice(v: &mut [f64]) {
        let mut chunks = v.chunks_exact_mut(8);
        for c in &mut chunks {
            // SAFETY: `c` has exactly eight elements.
            unsafe {
                let x = _mm512_loadu_pd(c.as_ptr());
                _mm512_storeu_pd(c.as_mut_ptr(), exp_neg_pd::<true>(x));
            }
        }
        let rest = chunks.into_remainder();
        let m = ((1u32 << rest.len()) - 1) as __mmask8;
        // SAFETY: the mask enables exactly the `rest.len()` lanes that exist; masked-off lanes
        // are neither read nor written.
        unsafe {
            let x = _mm512_maskz_loadu_pd(m, rest.as_ptr());
            _mm512_mask_storeu_pd(rest.as_mut_ptr(), m, exp_neg_pd::<true>(x));
        }
    }

    /// [`super::factor_diagonal_block`] for a full `W × W` block, its eight columns held in
    /// eight registers (lane q of `v[c]` is `L[j+q][j+c]`): every entry receives the same
    /// operations in the same order as in the scalar code (one rounding per fused update), so
    /// the bits agree; what changes is that the dependent chain from one pivot to the next is
    /// a few register operations instead of loads, stores and bounds checks. The strict upper
    /// triangle of the block is written back unchanged.
    ///
    /// # Safety
    /// The CPU must support AVX-512F; `a` must point to an `n × n` buffer and `j + W ≤ n`.
    #[allow(clippy::needless_range_loop)] // lanes and columns index as in the scalar code
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub unsafe fn factor_block(
        a: *mut f64,
        n: usize,
        j: usize,
        inv: &mut [f64; W],
        blk: &mut [[f64; W]; W],
    ) -> bool {
        let mut v = [_mm512_setzero_pd(); W];
        for (c, vc) in v.iter_mut().enumerate() {
            // SAFETY: rows j..j+W of column j+c < n lie inside the buffer.
            *vc = unsafe { _mm512_loadu_pd(a.cast_const().add(j + (j + c) * n)) };
        }
        // One step per column, each for a constant column so that it unrolls and `v` stays
        // in registers.
        if !(factor_step::<0>(&mut v, inv)
            && factor_step::<1>(&mut v, inv)
            && factor_step::<2>(&mut v, inv)
            && factor_step::<3>(&mut v, inv)
            && factor_step::<4>(&mut v, inv)
            && factor_step::<5>(&mut v, inv)
            && factor_step::<6>(&mut v, inv)
            && factor_step::<7>(&mut v, inv))
        {
            return false;
        }
        for c in 0..W {
            // SAFETY: as for the loads above.
            unsafe { _mm512_storeu_pd(a.add(j + (j + c) * n), v[c]) };
            let on = (0xFFu32 << c) as __mmask8;
            // SAFETY: `blk[c]` holds exactly eight doubles.
            unsafe { _mm512_storeu_pd(blk[c].as_mut_ptr(), _mm512_maskz_mov_pd(on, v[c])) };
        }
        true
    }

    /// Step `C` of [`factor_block`]: pivot C (false where it is not positive and finite), its
    /// column scaled, and the later columns updated.
    #[inline(always)]
    fn factor_step<const C: usize>(v: &mut [__m512d; W], inv: &mut [f64; W]) -> bool {
        // SAFETY: plain register arithmetic; AVX-512F is enabled in the caller
        // (`factor_block`), into which this is inlined.
        unsafe {
            let d = _mm512_cvtsd_f64(_mm512_permutexvar_pd(_mm512_set1_epi64(C as i64), v[C]));
            if !super::pivot_ok(d) {
                return false;
            }
            let s = d.sqrt();
            let r = 1.0 / s;
            inv[C] = r;
            let below = (0xFFu32 << (C + 1)) as __mmask8;
            let scaled = _mm512_mask_mul_pd(v[C], below, v[C], _mm512_set1_pd(r));
            v[C] = _mm512_mask_mov_pd(scaled, 1 << C, _mm512_set1_pd(s));
            for q2 in C + 1..W {
                let f = _mm512_permutexvar_pd(_mm512_set1_epi64(q2 as i64), v[C]);
                let from = (0xFFu32 << q2) as __mmask8;
                // v[q2][q] − v[C][q]·f for q ≥ q2, rounded once, as `madd(-a, f, v)`.
                v[q2] = _mm512_mask3_fnmadd_pd(v[C], f, v[q2], from);
            }
        }
        true
    }

    /// [`super::forward2_kernel`] by groups of `W` columns: the group's diagonal block solved
    /// in registers (the only dependent chain, a division and an update per column), then the
    /// rows below it updated eight at a time by the group's `W` columns. Every entry receives
    /// the same fused updates in the same (ascending column) order and the same division as
    /// in the column sweep, so the results have its bits; the rows below a block no longer
    /// wait for each column's division in turn.
    #[allow(clippy::needless_range_loop)] // lanes and columns index as in the scalar code
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub fn forward2(l: &[f64], n: usize, b1: &mut [f64], b2: &mut [f64]) {
        assert!(
            l.len() >= n * n && b1.len() >= n && b2.len() >= n,
            "buffers too small"
        );
        let (lp, p1, p2) = (l.as_ptr(), b1.as_mut_ptr(), b2.as_mut_ptr());
        let mut j = 0;
        while j + W <= n {
            // SAFETY (the block): rows j..j+W ≤ n of columns j..j+W of the n × n factor, and
            // entries j..j+W of both right-hand sides.
            let mut col = [_mm512_setzero_pd(); W];
            for (c, v) in col.iter_mut().enumerate() {
                *v = unsafe { _mm512_loadu_pd(lp.add(j + (j + c) * n)) };
            }
            let (mut x1, mut x2) =
                unsafe { (_mm512_loadu_pd(p1.add(j)), _mm512_loadu_pd(p2.add(j))) };
            let (mut z1, mut z2) = ([0.0f64; W], [0.0f64; W]);
            for c in 0..W {
                let idx = _mm512_set1_epi64(c as i64);
                let d = _mm512_cvtsd_f64(_mm512_permutexvar_pd(idx, col[c]));
                z1[c] = _mm512_cvtsd_f64(_mm512_permutexvar_pd(idx, x1)) / d;
                z2[c] = _mm512_cvtsd_f64(_mm512_permutexvar_pd(idx, x2)) / d;
                let below = (0xFFu32 << (c + 1)) as __mmask8;
                // b − l·z, rounded once, as `madd(-l, z, b)`.
                x1 = _mm512_mask3_fnmadd_pd(col[c], _mm512_set1_pd(z1[c]), x1, below);
                x2 = _mm512_mask3_fnmadd_pd(col[c], _mm512_set1_pd(z2[c]), x2, below);
            }
            // SAFETY: `z1`, `z2` hold W doubles; entries j..j+W of the right-hand sides.
            unsafe {
                _mm512_storeu_pd(p1.add(j), _mm512_loadu_pd(z1.as_ptr()));
                _mm512_storeu_pd(p2.add(j), _mm512_loadu_pd(z2.as_ptr()));
            }
            let (zb1, zb2): ([__m512d; W], [__m512d; W]) = (
                std::array::from_fn(|c| _mm512_set1_pd(z1[c])),
                std::array::from_fn(|c| _mm512_set1_pd(z2[c])),
            );
            let mut i = j + W;
            while i < n {
                let m = ((1u32 << (n - i).min(8)) - 1) as __mmask8;
                // SAFETY: rows i..i+8 masked to < n, of the right-hand sides and of columns
                // j..j+W < n of the factor; masked-off lanes are neither read nor written.
                unsafe {
                    let mut y1 = _mm512_maskz_loadu_pd(m, p1.add(i));
                    let mut y2 = _mm512_maskz_loadu_pd(m, p2.add(i));
                    for c in 0..W {
                        let lv = _mm512_maskz_loadu_pd(m, lp.add(i + (j + c) * n));
                        y1 = _mm512_fnmadd_pd(lv, zb1[c], y1);
                        y2 = _mm512_fnmadd_pd(lv, zb2[c], y2);
                    }
                    _mm512_mask_storeu_pd(p1.add(i), m, y1);
                    _mm512_mask_storeu_pd(p2.add(i), m, y2);
                }
                i += 8;
            }
            j += W;
        }
        // The last columns (fewer than W), by the column sweep.
        for j in j..n {
            let col = &l[j * n..j * n + n];
            let z1 = b1[j] / col[j];
            let z2 = b2[j] / col[j];
            b1[j] = z1;
            b2[j] = z2;
            for i in j + 1..n {
                b1[i] = (-col[i]).mul_add(z1, b1[i]);
                b2[i] = (-col[i]).mul_add(z2, b2[i]);
            }
        }
    }

    /// [`super::tile`] with AVX-512 intrinsics: up to 24 accumulators (8 columns × `NV ≤ 3`
    /// vectors of 8 rows), each step of the inner loop `NV` loads of column p and eight
    /// broadcast FMAs per vector; a tile's last vector is masked rather than padded. Only the
    /// first `cols` columns are stored (the last group of a matrix may be narrower than W).
    ///
    /// # Safety
    /// The CPU must support AVX-512F, `a` must point to an `n × n` buffer, and
    /// `i + rows ≤ n`, `rows ≤ 8·NV`, `j + cols ≤ n`, `cols ≤ W`, `k ≤ j`, and entries
    /// `j..j+W` of column `k − 1` must lie inside the buffer.
    #[allow(clippy::needless_range_loop)] // as in `super::tile`
    #[allow(clippy::too_many_arguments)]
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub unsafe fn tile<const NV: usize>(
        a: *mut f64,
        n: usize,
        i: usize,
        rows: usize,
        j: usize,
        cols: usize,
        k: usize,
        solve: Option<(&[f64; W], &[[f64; W]; W])>,
    ) {
        let mut m = [0 as __mmask8; NV];
        for (h, mh) in m.iter_mut().enumerate() {
            let r = rows.saturating_sub(8 * h).min(8);
            *mh = ((1u32 << r) - 1) as __mmask8;
        }
        let mut acc = [[_mm512_setzero_pd(); NV]; W];
        for p in 0..k {
            // SAFETY (all loads here): column p < k ≤ j < n; the row vectors start at rows
            // i, i+8, … and lanes at rows ≥ i + rows are masked off (not accessed), so only
            // rows < n are read; `wrapping_add` keeps the address arithmetic defined for the
            // masked-off vectors. Entries j..j+W of column p lie inside the buffer (asserted
            // by the caller); those of columns ≥ `cols` only feed accumulators never stored.
            let col = a.cast_const().wrapping_add(p * n);
            let pa = col.wrapping_add(i);
            // Columns lie n·8 bytes apart, beyond the hardware's stride prefetcher: fetch
            // the rows of a column a few steps ahead (a hint: any address is harmless).
            let ahead = pa.wrapping_add(PREFETCH * n);
            for h in 0..NV {
                _mm_prefetch::<_MM_HINT_T0>(ahead.wrapping_add(8 * h).cast());
            }
            _mm_prefetch::<_MM_HINT_T0>(ahead.wrapping_add(8 * NV - 1).cast());
            let mut v = [_mm512_setzero_pd(); NV];
            for h in 0..NV {
                v[h] = unsafe { _mm512_maskz_loadu_pd(m[h], pa.wrapping_add(8 * h)) };
            }
            for (c, acc_c) in acc.iter_mut().enumerate() {
                let b = _mm512_set1_pd(unsafe { *col.add(j + c) });
                for h in 0..NV {
                    acc_c[h] = _mm512_fmadd_pd(v[h], b, acc_c[h]);
                }
            }
        }
        // The tile itself, C − Σ, in the accumulators' registers (a second array would spill).
        // Loops over all W columns with `c < cols` inside (not `take(cols)`): a constant trip
        // count lets the compiler unroll them and keep the accumulators in registers.
        for (c, acc_c) in acc.iter_mut().enumerate() {
            if c < cols {
                // SAFETY: column j + c < n (c < cols ≤ n − j); rows as for the loads above.
                let pc = a.cast_const().wrapping_add((j + c) * n + i);
                for (h, v) in acc_c.iter_mut().enumerate() {
                    let cv = unsafe { _mm512_maskz_loadu_pd(m[h], pc.wrapping_add(8 * h)) };
                    *v = _mm512_sub_pd(cv, *v);
                }
            }
        }
        let x = &mut acc;
        if let Some((inv, blk)) = solve {
            solve_step::<NV, 0>(x, inv, blk);
            solve_step::<NV, 1>(x, inv, blk);
            solve_step::<NV, 2>(x, inv, blk);
            solve_step::<NV, 3>(x, inv, blk);
            solve_step::<NV, 4>(x, inv, blk);
            solve_step::<NV, 5>(x, inv, blk);
            solve_step::<NV, 6>(x, inv, blk);
            solve_step::<NV, 7>(x, inv, blk);
        }
        for (c, x_c) in x.iter().enumerate() {
            if c < cols {
                // SAFETY: as for the loads of the tile above; masked-off lanes are not written.
                let pc = a.wrapping_add((j + c) * n + i);
                for (h, v) in x_c.iter().enumerate() {
                    unsafe { _mm512_mask_storeu_pd(pc.wrapping_add(8 * h), m[h], *v) };
                }
            }
        }
    }

    /// Step `C` of the tile's solve against the diagonal block: column C scaled by its
    /// reciprocal pivot, then taken from the later columns (a constant column, so each step
    /// unrolls into register operations).
    #[allow(clippy::needless_range_loop)] // as in `tile`
    #[inline(always)]
    fn solve_step<const NV: usize, const C: usize>(
        x: &mut [[__m512d; NV]; W],
        inv: &[f64; W],
        blk: &[[f64; W]; W],
    ) {
        // SAFETY: plain register arithmetic; AVX-512F is enabled in the caller (`tile`),
        // into which this is inlined.
        unsafe {
            let r = _mm512_set1_pd(inv[C]);
            for h in 0..NV {
                x[C][h] = _mm512_mul_pd(x[C][h], r);
            }
            for q in C + 1..W {
                let f = _mm512_set1_pd(blk[C][q]);
                for h in 0..NV {
                    // x_q − x_c·f, rounded once, as `madd(-x_c, f, x_q)`.
                    x[q][h] = _mm512_fnmadd_pd(x[C][h], f, x[q][h]);
                }
            }
        }
    }
}

#[inline(always)]
fn forward_kernel<const FMA: bool>(l: &[f64], n: usize, b: &mut [f64]) {
    for j in 0..n {
        let col = &l[j * n..j * n + n];
        let z = b[j] / col[j];
        b[j] = z;
        for (bi, li) in b[j + 1..n].iter_mut().zip(&col[j + 1..n]) {
            *bi = madd::<FMA>(-li, z, *bi);
        }
    }
}

/// Two forward solves in one sweep over L, each column loaded once for both right-hand sides.
#[inline(always)]
fn forward2_kernel<const FMA: bool>(l: &[f64], n: usize, b1: &mut [f64], b2: &mut [f64]) {
    for j in 0..n {
        let col = &l[j * n..j * n + n];
        let z1 = b1[j] / col[j];
        let z2 = b2[j] / col[j];
        b1[j] = z1;
        b2[j] = z2;
        for ((x1, x2), li) in b1[j + 1..n]
            .iter_mut()
            .zip(b2[j + 1..n].iter_mut())
            .zip(&col[j + 1..n])
        {
            *x1 = madd::<FMA>(-li, z1, *x1);
            *x2 = madd::<FMA>(-li, z2, *x2);
        }
    }
}

#[inline(always)]
fn backward_kernel<const FMA: bool>(l: &[f64], n: usize, b: &mut [f64]) {
    for i in (0..n).rev() {
        let col = &l[i * n..i * n + n];
        let s = b[i] - dot_kernel::<FMA>(&col[i + 1..n], &b[i + 1..n]);
        b[i] = s / col[i];
    }
}
/// The constants of the vectorized exp, shared by the scalar kernel and the AVX-512 one so
/// that both keep the same bits: `exp(x) = 2^m · e^r`, `m = round(x·log2 e)` by the magic-number
/// trick, `r = x − m·ln 2` in two parts (Cody–Waite), `e^r` by its Taylor polynomial.
mod exp_consts {
    pub const LOG2E: f64 = std::f64::consts::LOG2_E;
    pub const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    pub const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    /// 1.5 · 2^52: adding it rounds to an integer held in the low bits.
    pub const MAGIC: f64 = 6_755_399_441_055_744.0;
    /// 1/i! for i = 12 down to 0 (Horner order).
    pub const C: [f64; 13] = [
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
}

/// `v ← exp(−v)` for every `v ≥ 0` (a correlation `exp(−Σθd²)`), branch-free so it
/// vectorizes: `exp(x) = 2^m · e^r` with `m = round(x/ln 2)`, `|r| ≤ ln2/2`, `e^r` by its
/// Taylor polynomial to degree 12 (truncation < 2e-17 relative), 2^m by building the
/// exponent bits. Accurate to a few ulp (tested against `f64::exp`); arguments beyond 708
/// give exp(−708) ≈ 3e-308 instead of a subnormal or 0, a difference far below any tolerance
/// of a correlation matrix whose diagonal is 1. NaN stays NaN.
#[inline(always)]
pub(crate) fn exp_neg_kernel<const FMA: bool>(v: &mut [f64]) {
    use exp_consts::*;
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

/// Rows per register tile of the factorization in each build: 24 rows × 8 columns are 24 of
/// AVX-512's 32 vector registers; AVX2 has 16, so 8 rows (16 accumulators, some spilling but
/// measured faster than 4); the portable build takes 4.
const MR_AVX512: usize = 24;
const MR_AVX2: usize = 8;
const MR_PORTABLE: usize = 4;

#[cfg(target_arch = "x86_64")]
mod fast {
    use super::{MR_AVX2, MR_AVX512};

    #[target_feature(enable = "avx2,fma")]
    pub fn dot(a: &[f64], b: &[f64]) -> f64 {
        super::dot_kernel::<true>(a, b)
    }
    #[target_feature(enable = "avx2,fma")]
    pub fn cholesky(a: &mut [f64], n: usize) -> bool {
        super::cholesky_kernel::<true, MR_AVX2, false>(a, n)
    }
    #[target_feature(enable = "avx2,fma")]
    pub fn forward(l: &[f64], n: usize, b: &mut [f64]) {
        super::forward_kernel::<true>(l, n, b)
    }
    #[target_feature(enable = "avx2,fma")]
    pub fn forward2(l: &[f64], n: usize, b1: &mut [f64], b2: &mut [f64]) {
        super::forward2_kernel::<true>(l, n, b1, b2)
    }
    #[target_feature(enable = "avx2,fma")]
    pub fn exp_neg(v: &mut [f64]) {
        super::exp_neg_kernel::<true>(v)
    }
    #[target_feature(enable = "avx2,fma")]
    pub fn backward(l: &[f64], n: usize, b: &mut [f64]) {
        super::backward_kernel::<true>(l, n, b)
    }

    #[target_feature(enable = "avx512f,avx2,fma")]
    pub fn dot512(a: &[f64], b: &[f64]) -> f64 {
        super::dot_kernel::<true>(a, b)
    }
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub fn cholesky512(a: &mut [f64], n: usize) -> bool {
        super::cholesky_kernel::<true, MR_AVX512, true>(a, n)
    }
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub fn forward512(l: &[f64], n: usize, b: &mut [f64]) {
        super::forward_kernel::<true>(l, n, b)
    }
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub fn forward2_512(l: &[f64], n: usize, b1: &mut [f64], b2: &mut [f64]) {
        super::avx512::forward2(l, n, b1, b2)
    }
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub fn exp_neg512(v: &mut [f64]) {
        super::avx512::exp_neg_slice(v)
    }
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub fn backward512(l: &[f64], n: usize, b: &mut [f64]) {
        super::backward_kernel::<true>(l, n, b)
    }
}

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
            Level::Avx2 => return unsafe { $fast },
            Level::Portable => {}
        }
        $portable
    }};
}

/// Dot product (vectorized; see the kernels' note on reproducibility).
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    dispatch!(
        fast::dot(a, b),
        fast::dot512(a, b),
        dot_kernel::<false>(a, b)
    )
}

/// Cholesky factorization `A = L Lᵀ` in place (column-major lower triangle read and written;
/// the strict upper triangle may be overwritten and must not be relied on). Returns false,
/// leaving the buffer partly overwritten, when a pivot is not positive (the matrix is not
/// numerically positive definite) or not finite.
pub fn cholesky(a: &mut [f64], n: usize) -> bool {
    dispatch!(
        fast::cholesky(a, n),
        fast::cholesky512(a, n),
        cholesky_kernel::<false, MR_PORTABLE, false>(a, n)
    )
}

/// The portable build of [`cholesky`], for tests.
#[cfg(test)]
fn cholesky_portable(a: &mut [f64], n: usize) -> bool {
    cholesky_kernel::<false, MR_PORTABLE, false>(a, n)
}

/// Solves `L z = b` in place (forward substitution, a sweep down the columns of L).
pub fn forward(l: &[f64], n: usize, b: &mut [f64]) {
    dispatch!(
        fast::forward(l, n, b),
        fast::forward512(l, n, b),
        forward_kernel::<false>(l, n, b)
    )
}

/// [`forward`] for two right-hand sides at once (one pass over L instead of two); each result
/// has the same bits as [`forward`] would give it.
pub fn forward2(l: &[f64], n: usize, b1: &mut [f64], b2: &mut [f64]) {
    dispatch!(
        fast::forward2(l, n, b1, b2),
        fast::forward2_512(l, n, b1, b2),
        forward2_kernel::<false>(l, n, b1, b2)
    )
}

/// Solves `Lᵀ x = b` in place (backward substitution, a contiguous dot product per column).
pub fn backward(l: &[f64], n: usize, b: &mut [f64]) {
    dispatch!(
        fast::backward(l, n, b),
        fast::backward512(l, n, b),
        backward_kernel::<false>(l, n, b)
    )
}

/// `v ← exp(−v)` elementwise for `v ≥ 0`, vectorized: `exp(x) = 2^m · e^r` with
/// `m = round(x/ln 2)`, `|r| ≤ ln2/2` and `e^r` by its degree-12 Taylor polynomial; accurate to
/// a few ulp (tested against `f64::exp`). Arguments beyond 708 give exp(−708) ≈ 3e-308.
pub fn exp_neg(v: &mut [f64]) {
    dispatch!(
        fast::exp_neg(v),
        fast::exp_neg512(v),
        exp_neg_kernel::<false>(v)
    )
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
                        (l[i + j * n] - lref[(i, j)]).abs() < 1e-12 * (1.0 + lref[(i, j)].abs())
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
    fn the_avx512_exp_has_the_bits_of_the_fma_kernel() {
        #[cfg(target_arch = "x86_64")]
        if level() == Level::Avx512 {
            let mut xs: Vec<f64> = (0..4_001).map(|i| i as f64 * 0.1777).collect();
            xs.extend([0.0, -0.0, 1e-300, 708.0, 709.0, f64::INFINITY, f64::NAN]);
            let mut v = xs.clone();
            // SAFETY: AVX-512F was detected just above.
            unsafe { fast::exp_neg512(&mut v) };
            let mut w = xs.clone();
            exp_neg_kernel::<true>(&mut w);
            for ((x, a), b) in xs.iter().zip(&v).zip(&w) {
                assert_eq!(a.to_bits(), b.to_bits(), "exp(-{x})");
            }
        }
    }

    #[test]
    fn fused_forward_solves_equal_two_single_ones() {
        let n = 77;
        let mut l = spd(n);
        assert!(cholesky(&mut l, n));
        let b1: Vec<f64> = (0..n).map(|i| 1.0 + (i as f64).cos()).collect();
        let b2: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
        let (mut x1, mut x2) = (b1.clone(), b2.clone());
        forward2(&l, n, &mut x1, &mut x2);
        let (mut y1, mut y2) = (b1, b2);
        forward(&l, n, &mut y1);
        forward(&l, n, &mut y2);
        assert_eq!(x1, y1);
        assert_eq!(x2, y2);
    }

    #[test]
    fn portable_and_fast_kernels_agree() {
        for n in [3usize, 4, 9, 50] {
            let a = spd(n);
            let (mut l1, mut l2) = (a.clone(), a.clone());
            assert!(cholesky_portable(&mut l1, n));
            assert!(cholesky(&mut l2, n));
            for i in 0..n {
                for j in 0..=i {
                    let (x, y) = (l1[i + j * n], l2[i + j * n]);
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
    fn every_build_factors_like_nalgebra_at_all_tile_edges() {
        for n in [7usize, 8, 9, 31, 32, 33, 40, 64, 65, 130, 200, 301] {
            let a = spd(n);
            let m = nalgebra::DMatrix::from_row_slice(n, n, &a);
            let lref = nalgebra::Cholesky::new(m).expect("SPD by construction").l();
            let (mut l2, mut l3, mut l4) = (a.clone(), a.clone(), a.clone());
            assert!(cholesky_portable(&mut l2, n));
            assert!(cholesky(&mut l3, n));
            // The AVX2 build too, where this machine has it (it may be running AVX-512).
            #[cfg(target_arch = "x86_64")]
            if level() != Level::Portable {
                // SAFETY: AVX2 and FMA were detected (`level` is not portable).
                assert!(unsafe { fast::cholesky(&mut l4, n) });
            } else {
                l4.clone_from(&l2);
            }
            #[cfg(not(target_arch = "x86_64"))]
            l4.clone_from(&l2);
            for i in 0..n {
                for j in 0..=i {
                    let x = lref[(i, j)];
                    for y in [l2[i + j * n], l3[i + j * n], l4[i + j * n]] {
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
            n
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
