//! The AVX-512 build of the kernels: hand-written factorization tiles, the fused forward solve
//! and the vectorized exponential, each with the bits of its portable twin compiled for FMA
//! (tested), and the portable bodies compiled for AVX-512 elsewhere.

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
            // SAFETY: as for the block; rows j..j+W of column j + c < n.
            *v = unsafe { _mm512_loadu_pd(lp.add(j + (j + c) * n)) };
        }
        // SAFETY: as for the block; entries j..j+W ≤ n of both right-hand sides.
        let (mut x1, mut x2) = unsafe { (_mm512_loadu_pd(p1.add(j)), _mm512_loadu_pd(p2.add(j))) };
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
            // SAFETY: as for the loads above; masked-off lanes are not read.
            v[h] = unsafe { _mm512_maskz_loadu_pd(m[h], pa.wrapping_add(8 * h)) };
        }
        for (c, acc_c) in acc.iter_mut().enumerate() {
            // SAFETY: as for the loads above; entry j + c < j + W of column p is in the buffer.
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
                // SAFETY: as just above; masked-off lanes are not read.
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
                // SAFETY: as just above; masked-off lanes are not written.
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

/// The AVX-512 tile for `rows` rows and the first `cols` columns of the group at `j`, with
/// as many vectors as the rows need (a short last tile computes no empty vectors).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn x512_tile(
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
            && rows <= MR
            && j + cols <= n
            && cols <= W
            && k <= j
            && (k == 0 || (k - 1) * n + j + W <= n * n),
        "tile out of range"
    );
    let p = a.as_mut_ptr();
    // SAFETY: only the AVX-512 build (`cholesky512`, run only where `level` detected
    // AVX-512F) calls this; the assertion keeps every row, column and earlier column the
    // tile touches inside the n × n buffer.
    unsafe {
        match rows.div_ceil(8) {
            0 => {}
            1 => tile::<1>(p, n, i, rows, j, cols, k, solve),
            2 => tile::<2>(p, n, i, rows, j, cols, k, solve),
            _ => tile::<3>(p, n, i, rows, j, cols, k, solve),
        }
    }
}

use super::MR_AVX512;

#[target_feature(enable = "avx512f,avx2,fma")]
pub fn dot512(a: &[f64], b: &[f64]) -> f64 {
    super::dot_kernel::<true>(a, b)
}
#[target_feature(enable = "avx512f,avx2,fma")]
pub fn row_dots512(m: &[f64], n: usize, v: &[f64], out: &mut [f64]) {
    super::row_dots_kernel::<true>(m, n, v, out);
}
#[target_feature(enable = "avx512f,avx2,fma")]
pub fn cholesky512(a: &mut [f64], n: usize) -> bool {
    super::cholesky_kernel::<true, MR_AVX512, { super::HAND_AVX512 }>(a, n)
}
#[target_feature(enable = "avx512f,avx2,fma")]
pub fn forward512(l: &[f64], n: usize, b: &mut [f64]) {
    super::forward_kernel::<true>(l, n, b);
}
#[target_feature(enable = "avx512f,avx2,fma")]
pub fn forward2_512(l: &[f64], n: usize, b1: &mut [f64], b2: &mut [f64]) {
    forward2(l, n, b1, b2);
}
#[target_feature(enable = "avx512f,avx2,fma")]
pub fn chol_inverse512(l: &[f64], n: usize, out: &mut [f64], work: &mut [f64]) {
    // The portable kernel's bits (as before), by the AVX2 blocks.
    super::avx2::chol_inverse_by_reciprocals(l, n, out, work);
}
#[target_feature(enable = "avx512f,avx2,fma")]
pub fn factor_inverse512(l: &[f64], n: usize, z: &mut [f64]) {
    super::avx2::factor_inverse_by_reciprocals(l, n, z);
}
#[target_feature(enable = "avx512f,avx2,fma")]
pub fn exp_neg512(v: &mut [f64]) {
    exp_neg_slice(v);
}
#[target_feature(enable = "avx512f,avx2,fma")]
pub fn backward512(l: &[f64], n: usize, b: &mut [f64]) {
    super::backward_kernel::<true>(l, n, b);
}

/// [`super::lower_mul`] on eight lanes: blocks of `8·V` rows, each entry the same chain of
/// fused multiply-adds in order of j as the AVX2 and portable kernels (tested bit for bit),
/// half the instructions of the AVX2 blocks where the FMA units are 512 bits wide.
#[target_feature(enable = "avx512f,avx2,fma")]
pub fn lower_mul512<const R: usize>(
    z: &[f64],
    stride: usize,
    n: usize,
    k: [&[f64]; R],
    out: [&mut [f64]; R],
) {
    // `R · V` running sums: 8 independent chains where the block stays within the stride's
    // multiple of 32 rows (4 for one vector).
    match R {
        1 | 2 => lower_mul_blocked512::<R, 4>(z, stride, n, k, out),
        3 | 4 => lower_mul_blocked512::<R, 2>(z, stride, n, k, out),
        _ => lower_mul_blocked512::<R, 1>(z, stride, n, k, out),
    }
}

#[allow(clippy::needless_range_loop)] // as in `super::tile`
#[target_feature(enable = "avx512f,avx2,fma")]
fn lower_mul_blocked512<const R: usize, const V: usize>(
    z: &[f64],
    stride: usize,
    n: usize,
    k: [&[f64]; R],
    out: [&mut [f64]; R],
) {
    let t = 8 * V;
    super::portable::check_lower_mul(z, stride, n, t, &k, &out);
    let mut i0 = 0;
    while i0 < n {
        let mut acc = [[_mm512_setzero_pd(); V]; R];
        for j in 0..(i0 + t).min(n) {
            // SAFETY: rows i0..i0 + t ≤ stride of column j < n, inside the asserted
            // stride × n buffer.
            let p = unsafe { z.as_ptr().add(j * stride + i0) };
            let mut col = [_mm512_setzero_pd(); V];
            for v in 0..V {
                // SAFETY: as above.
                col[v] = unsafe { _mm512_loadu_pd(p.add(8 * v)) };
            }
            for r in 0..R {
                let kj = _mm512_set1_pd(k[r][j]);
                for v in 0..V {
                    acc[r][v] = _mm512_fmadd_pd(col[v], kj, acc[r][v]);
                }
            }
        }
        let m = t.min(n - i0);
        for r in 0..R {
            let o = &mut out[r][i0..i0 + m];
            for v in 0..V {
                let lo = 8 * v;
                if lo >= m {
                    break;
                }
                let rows = (m - lo).min(8);
                // The block's last vector may reach past the product's n rows: masked.
                let mask: __mmask8 = if rows == 8 { 0xff } else { (1u8 << rows) - 1 };
                // SAFETY: the mask writes rows lo..lo + rows ≤ m = o.len().
                unsafe { _mm512_mask_storeu_pd(o.as_mut_ptr().add(lo), mask, acc[r][v]) };
            }
        }
        i0 += t;
    }
}
