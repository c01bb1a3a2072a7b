//! The AVX2 + FMA build of the kernels: the portable bodies compiled for AVX2 + FMA, and a
//! hand-written factorization tile (the compiler spills the portable tile's accumulators on
//! AVX2's 16 vector registers).

use super::*;
use std::arch::x86_64::*;

/// How many columns ahead the tile prefetches (as the AVX-512 tile).
const PREFETCH: usize = 16;
/// Earlier columns per block of the tile's sums: the block's rows (12 × 32 doubles, in 64
/// cache lines) stay in L1 for the second half of the group.
const KB: usize = 32;

/// The former AVX2 factorization (portable tiles of 8 rows compiled for AVX2 + FMA): the
/// reference the hand-written tile must match bit for bit, and the benchmark's baseline.
#[target_feature(enable = "avx2,fma")]
pub fn cholesky_portable_tiles(a: &mut [f64], n: usize) -> bool {
    super::cholesky_kernel::<true, 8, HAND_NONE>(a, n)
}

/// [`super::tile`] on AVX2 for `rows ≤ 12` rows of the full group at `j` (`W` columns): the
/// columns in two passes of four, each with `3 × 4` vector accumulators over all `k` earlier
/// columns, then `C − Σ`, the solve against the diagonal block, and the store; per entry the
/// same operations in the same order as the portable tile compiled for FMA.
#[inline(always)]
pub(super) fn x2_tile(
    a: &mut [f64],
    n: usize,
    i: usize,
    rows: usize,
    j: usize,
    k: usize,
    solve: Option<(&[f64; W], &[[f64; W]; W])>,
) {
    assert!(
        a.len() >= n * n && i + rows <= n && rows <= 12 && j + W <= n && k <= j,
        "tile out of range"
    );
    // SAFETY: only the AVX2 build (`avx2::cholesky`, run only where the path has AVX2 and
    // FMA) calls this; the assertion keeps every row, column and earlier column the tile
    // touches inside the n × n buffer.
    unsafe {
        let p = a.as_mut_ptr();
        match (rows.div_ceil(4), rows.is_multiple_of(4)) {
            (0, _) => {}
            (1, true) => tile::<1, true>(p, n, i, rows, j, k, solve),
            (1, false) => tile::<1, false>(p, n, i, rows, j, k, solve),
            (2, true) => tile::<2, true>(p, n, i, rows, j, k, solve),
            (2, false) => tile::<2, false>(p, n, i, rows, j, k, solve),
            (_, true) => tile::<3, true>(p, n, i, rows, j, k, solve),
            (_, false) => tile::<3, false>(p, n, i, rows, j, k, solve),
        }
    }
}

#[allow(clippy::needless_range_loop)] // as in `super::tile`
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn tile<const NV: usize, const FULL: bool>(
    a: *mut f64,
    n: usize,
    i: usize,
    rows: usize,
    j: usize,
    k: usize,
    solve: Option<(&[f64; W], &[[f64; W]; W])>,
) {
    let lane = _mm256_setr_epi64x(0, 1, 2, 3);
    let mut m = [_mm256_setzero_si256(); NV];
    for (h, mh) in m.iter_mut().enumerate() {
        let r = rows.saturating_sub(4 * h).min(4) as i64;
        *mh = _mm256_cmpgt_epi64(_mm256_set1_epi64x(r), lane);
    }
    // The sums over the earlier columns, by blocks of `KB` columns: both halves of the group
    // take the block in turn (the second finds its rows in L1), each continuing its chains
    // from the partial sums kept here (stored and reloaded exactly, so the order of each
    // entry's additions is the portable tile's).
    let mut acc = [[[_mm256_setzero_pd(); NV]; 4]; 2];
    let mut p0 = 0;
    while p0 < k {
        let p1 = (p0 + KB).min(k);
        for (half, acc_h) in acc.iter_mut().enumerate() {
            let mut s = *acc_h;
            for p in p0..p1 {
                // SAFETY (all loads here): column p < k ≤ j < n; the row vectors start at
                // rows i, i+4, … and lanes at rows ≥ i + rows are masked off (not accessed;
                // a full tile's rows are all < n); `wrapping_add` keeps the address
                // arithmetic defined for masked-off vectors. Entries j..j+W of column p lie inside the buffer (asserted by the
                // caller).
                let col = a.cast_const().wrapping_add(p * n);
                let pa = col.wrapping_add(i);
                if half == 0 {
                    let ahead = pa.wrapping_add(PREFETCH * n);
                    _mm_prefetch::<_MM_HINT_T0>(ahead.cast());
                    _mm_prefetch::<_MM_HINT_T0>(ahead.wrapping_add(4 * NV - 1).cast());
                }
                let mut v = [_mm256_setzero_pd(); NV];
                for h in 0..NV {
                    // A full tile needs no mask (a masked load costs more than a plain one).
                    v[h] = if FULL {
                        // SAFETY: as above; a full tile's rows i + 4h .. i + 4h + 3 are all < n.
                        unsafe { _mm256_loadu_pd(pa.add(4 * h)) }
                    } else {
                        // SAFETY: as above; lanes at rows ≥ i + rows are masked off, not read.
                        unsafe { _mm256_maskload_pd(pa.wrapping_add(4 * h), m[h]) }
                    };
                }
                for (c, s_c) in s.iter_mut().enumerate() {
                    // SAFETY: as above; entry j + 4·half + c < j + W of column p is in the buffer.
                    let b = _mm256_set1_pd(unsafe { *col.add(j + 4 * half + c) });
                    for h in 0..NV {
                        s_c[h] = _mm256_fmadd_pd(v[h], b, s_c[h]);
                    }
                }
            }
            *acc_h = s;
        }
        p0 = p1;
    }
    let mut x = [[_mm256_setzero_pd(); NV]; W];
    for (half, acc_h) in acc.iter().enumerate() {
        for (c, acc_c) in acc_h.iter().enumerate() {
            // SAFETY: column j + 4·half + c < n; rows as for the loads above.
            let pc = a.cast_const().wrapping_add((j + 4 * half + c) * n + i);
            for h in 0..NV {
                // SAFETY: as just above; masked-off lanes are not read.
                let cv = unsafe { _mm256_maskload_pd(pc.wrapping_add(4 * h), m[h]) };
                x[4 * half + c][h] = _mm256_sub_pd(cv, acc_c[h]);
            }
        }
    }
    if let Some((inv, blk)) = solve {
        for c in 0..W {
            let r = _mm256_set1_pd(inv[c]);
            for h in 0..NV {
                x[c][h] = _mm256_mul_pd(x[c][h], r);
            }
            for q in c + 1..W {
                let f = _mm256_set1_pd(blk[c][q]);
                for h in 0..NV {
                    // −x·f + x_q, one rounding: the portable `madd(−x, f, x_q)`.
                    x[q][h] = _mm256_fnmadd_pd(x[c][h], f, x[q][h]);
                }
            }
        }
    }
    for (c, x_c) in x.iter().enumerate() {
        // SAFETY: as for the loads of the tile above; masked-off lanes are not written.
        let pc = a.wrapping_add((j + c) * n + i);
        for h in 0..NV {
            // SAFETY: as just above; masked-off lanes are not written.
            unsafe { _mm256_maskstore_pd(pc.wrapping_add(4 * h), m[h], x_c[h]) };
        }
    }
}

#[target_feature(enable = "avx2,fma")]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    super::dot_kernel::<true>(a, b)
}
#[target_feature(enable = "avx2,fma")]
pub fn cholesky(a: &mut [f64], n: usize) -> bool {
    super::cholesky_kernel::<true, MR_AVX2, HAND_AVX2>(a, n)
}
#[target_feature(enable = "avx2,fma")]
pub fn forward(l: &[f64], n: usize, b: &mut [f64]) {
    super::forward_kernel::<true>(l, n, b);
}
#[target_feature(enable = "avx2,fma")]
pub fn forward2(l: &[f64], n: usize, b1: &mut [f64], b2: &mut [f64]) {
    super::forward2_kernel::<true>(l, n, b1, b2);
}
#[target_feature(enable = "avx2,fma")]
pub fn exp_neg(v: &mut [f64]) {
    super::exp_neg_kernel::<true>(v);
}
#[target_feature(enable = "avx2,fma")]
pub fn backward(l: &[f64], n: usize, b: &mut [f64]) {
    super::backward_kernel::<true>(l, n, b);
}
