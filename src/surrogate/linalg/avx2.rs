//! The AVX2 + FMA build of the kernels: the portable bodies compiled for AVX2 + FMA, and a
//! hand-written factorization (the compiler spills the portable tile's accumulators on AVX2's
//! 16 vector registers).
//!
//! The factorization ([`cholesky`]) keeps a second, packed copy of the factor's finished
//! entries: rows in panels of four, each panel holding its four rows' entries column after
//! column (`P[r/4][p][r % 4]`, columns `0..4·(r/4 + 1)` only, the panels one after another in a
//! per-thread buffer aligned to a cache line). A tile's sums then read three panels and the
//! group's two panels as contiguous streams, 32 bytes per earlier column, that the hardware
//! prefetchers follow, instead of one or two cache lines of a column-major column `n` doubles
//! apart per earlier column; and its inner loop is written in assembly, so that its twelve
//! accumulators stay in registers (the compiler kept one in memory, a store-to-load chain in
//! every step). Per entry the operations and their order are those of the portable tiles
//! compiled for FMA (tested bit for bit): packing moves finished values, it computes nothing.

use super::*;
use std::arch::asm;
use std::arch::x86_64::*;
use std::cell::RefCell;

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

/// The lane masks of a tile's `rows` rows in NV vectors of four: lane l of vector h is on
/// where 4·h + l < rows, so the masked loads and stores of a partial tile touch only its rows.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn row_masks<const NV: usize>(rows: usize) -> [__m256i; NV] {
    let lane = _mm256_setr_epi64x(0, 1, 2, 3);
    let mut m = [_mm256_setzero_si256(); NV];
    for (h, mh) in m.iter_mut().enumerate() {
        let r = rows.saturating_sub(4 * h).min(4) as i64;
        *mh = _mm256_cmpgt_epi64(_mm256_set1_epi64x(r), lane);
    }
    m
}

/// A tile's solve against the factored diagonal block, for both tile builds: column c is
/// scaled by `inv[c]` (1 / the diagonal), then taken out of the later columns with one
/// rounding each, the portable tile's `madd(−x, f, x_q)`, so the bits are the portable FMA
/// build's.
#[allow(clippy::needless_range_loop)] // as in `super::tile`
#[inline]
#[target_feature(enable = "avx2,fma")]
fn solve_tile<const NV: usize>(x: &mut [[__m256d; NV]; W], inv: &[f64; W], blk: &[[f64; W]; W]) {
    for c in 0..W {
        let r = _mm256_set1_pd(inv[c]);
        for h in 0..NV {
            x[c][h] = _mm256_mul_pd(x[c][h], r);
        }
        for q in c + 1..W {
            let f = _mm256_set1_pd(blk[c][q]);
            for h in 0..NV {
                x[q][h] = _mm256_fnmadd_pd(x[c][h], f, x[q][h]);
            }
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
    let m = row_masks::<NV>(rows);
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
        solve_tile(&mut x, inv, blk);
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
pub fn row_dots(m: &[f64], n: usize, v: &[f64], out: &mut [f64]) {
    super::row_dots_kernel::<true>(m, n, v, out);
}
/// The AVX2 factorization before the packed panels (the hand-written tile on the column-major
/// buffer): the same bits, for the benchmark's comparison and the tests.
#[target_feature(enable = "avx2,fma")]
pub fn cholesky_unpacked(a: &mut [f64], n: usize) -> bool {
    super::cholesky_kernel::<true, MR_AVX2, HAND_AVX2>(a, n)
}

thread_local! {
    /// The packed copy of the factor ([`cholesky`]), kept per thread so that the likelihood's
    /// evaluations allocate nothing after the first.
    static PACKED: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// The AVX2 build of [`super::cholesky`]: left-looking by groups of `W` columns as
/// [`super::cholesky_kernel`], the sums read from packed panels (see the module docs).
///
/// # Safety
/// The CPU must support AVX2 and FMA.
pub unsafe fn cholesky(a: &mut [f64], n: usize) -> bool {
    PACKED.with(|cell| match cell.try_borrow_mut() {
        // SAFETY: the caller guarantees AVX2 and FMA.
        Ok(mut buf) => unsafe { cholesky_packed(a, n, &mut buf) },
        // Not reached (nothing here calls back into the factorization); a fresh buffer keeps
        // it correct anyway.
        // SAFETY: as above.
        Err(_) => unsafe { cholesky_packed(a, n, &mut Vec::new()) },
    })
}

/// Where panel `r` (rows `4r..4r+4`, columns `0..4r+4`, four doubles each) starts in the
/// packed buffer: after panels `0..r`, `16·(r'+1)` doubles each.
#[inline(always)]
fn panel(r: usize) -> usize {
    8 * r * (r + 1)
}

/// [`cholesky`] with the packed buffer `buf` (grown as needed; its old contents are never
/// read: every entry is written before it is read, the lanes beyond row n are zeroed first).
#[target_feature(enable = "avx2,fma")]
fn cholesky_packed(a: &mut [f64], n: usize, buf: &mut Vec<f64>) -> bool {
    assert!(a.len() >= n * n, "buffer smaller than n²");
    let np = n.div_ceil(4);
    let len = panel(np);
    if buf.len() < len + 8 {
        buf.resize(len + 8, 0.0);
    }
    // A cache-line start for the panels (every panel, and every column in it, is then
    // 32-byte aligned); a misaligned start would only be slower.
    let off = buf.as_ptr().align_offset(64).min(8);
    let pk = &mut buf[off..off + len];
    if !n.is_multiple_of(4) {
        // The last panel's lanes beyond row n: zero, so full-width loads of it add zeros.
        let base = panel(np - 1);
        for p in 0..4 * np {
            pk[base + 4 * p + n % 4..base + 4 * p + 4].fill(0.0);
        }
    }
    let mut inv = [0.0f64; W];
    let mut blk = [[0.0f64; W]; W];
    let mut j = 0;
    while j < n {
        let w = W.min(n - j);
        if w < W {
            last_group_update_packed(a, pk, n, j, w);
            return factor_diagonal_block::<true>(a, n, j, w, &mut inv, &mut blk);
        }
        // As `cholesky_kernel`: the rows sharing a tile with the diagonal block updated,
        // the block factored, those rows solved, then the tiles below updated and solved.
        let head = W.max(MR_AVX2).min(n - j);
        let mut i = j;
        while i < j + head {
            let r = MR_AVX2.min(j + head - i);
            packed_tile(a, pk, n, i, r, j, j, None);
            i += r;
        }
        if !factor_diagonal_block::<true>(a, n, j, W, &mut inv, &mut blk) {
            return false;
        }
        let mut i = j + W;
        while i < j + head {
            let r = MR_AVX2.min(j + head - i);
            packed_tile(a, pk, n, i, r, j, 0, Some((&inv, &blk)));
            i += r;
        }
        let mut i = j + head;
        while i < n {
            let r = MR_AVX2.min(n - i);
            packed_tile(a, pk, n, i, r, j, j, Some((&inv, &blk)));
            i += r;
        }
        j += W;
    }
    true
}

/// [`super::last_group_update`] from the packed panels: the sums of the last, narrower group's
/// diagonal block (`w < W` columns at j, rows j..n), each entry's chain over the earlier
/// columns in a vector lane, in order, then subtracted from the entry.
#[allow(clippy::needless_range_loop)] // as in `super::tile`
#[target_feature(enable = "avx2,fma")]
fn last_group_update_packed(a: &mut [f64], pk: &[f64], n: usize, j: usize, w: usize) {
    let nv = w.div_ceil(4);
    assert!(
        j + w == n && w < W && j.is_multiple_of(4) && pk.len() >= panel(n.div_ceil(4)),
        "last group out of range"
    );
    for c0 in (0..w).step_by(4) {
        let mut acc = [[_mm256_setzero_pd(); 2]; 4];
        for p in 0..j {
            let mut v = [_mm256_setzero_pd(); 2];
            for h in 0..nv {
                let at = panel(j / 4 + h) + 4 * p;
                // SAFETY: panel j/4 + h holds rows below n (h < nv ≤ 2, j + 4h < n) and
                // columns up to 4·(j/4 + h + 1) > p; four doubles from `at` lie in `pk`.
                v[h] = unsafe { _mm256_loadu_pd(pk[at..at + 4].as_ptr()) };
            }
            for c in c0..w.min(c0 + 4) {
                let b = _mm256_set1_pd(pk[panel((j + c) / 4) + 4 * p + (j + c) % 4]);
                for h in 0..nv {
                    acc[c - c0][h] = _mm256_fmadd_pd(v[h], b, acc[c - c0][h]);
                }
            }
        }
        for c in c0..w.min(c0 + 4) {
            let mut s = [0.0f64; 8];
            for h in 0..nv {
                // SAFETY: `s` holds eight doubles.
                unsafe { _mm256_storeu_pd(s[4 * h..].as_mut_ptr(), acc[c - c0][h]) };
            }
            for r in c..w {
                a[j + r + (j + c) * n] -= s[r];
            }
        }
    }
}

/// One tile of the packed factorization: [`x2_tile`]'s operations, the sums over earlier
/// columns read from the packed panels, the finished entries (after the solve) stored into
/// them as well as into `a`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn packed_tile(
    a: &mut [f64],
    pk: &mut [f64],
    n: usize,
    i: usize,
    rows: usize,
    j: usize,
    k: usize,
    solve: Option<(&[f64; W], &[[f64; W]; W])>,
) {
    assert!(
        a.len() >= n * n
            && pk.len() >= panel(n.div_ceil(4))
            && i.is_multiple_of(4)
            && j.is_multiple_of(4)
            && i + rows <= n
            && rows <= 12
            && j + W <= n
            && k <= j
            && (solve.is_none() || i >= j + W),
        "tile out of range"
    );
    // SAFETY: only the AVX2 build (`cholesky_packed`, run only where the path has AVX2 and
    // FMA) calls this; the assertion keeps every entry the tile touches inside `a` and `pk`
    // (see `ptile`).
    unsafe {
        let (p, q) = (a.as_mut_ptr(), pk.as_mut_ptr());
        match (rows.div_ceil(4), rows.is_multiple_of(4)) {
            (0, _) => {}
            (1, true) => ptile::<1, true>(p, q, n, i, rows, j, k, solve),
            (1, false) => ptile::<1, false>(p, q, n, i, rows, j, k, solve),
            (2, true) => ptile::<2, true>(p, q, n, i, rows, j, k, solve),
            (2, false) => ptile::<2, false>(p, q, n, i, rows, j, k, solve),
            (_, true) => ptile::<3, true>(p, q, n, i, rows, j, k, solve),
            (_, false) => ptile::<3, false>(p, q, n, i, rows, j, k, solve),
        }
    }
}

/// `s[c][h] += A_h(p) · B_c(p)` for the earlier columns `p` of `range` in order, one fused
/// multiply-add per entry and column (the portable tile's chain), twelve accumulators in
/// registers: `A_h(p)` the four doubles at `a[h] + 4p`, `B_c(p)` the double at `b + 4p + c`.
///
/// # Safety
/// The CPU must support AVX2 and FMA; for every p in `range`, the four doubles at
/// `a[h] + 4p` (h < 3) and at `b + 4p` must be readable.
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn sums_3x4(
    s: &mut [[__m256d; 3]; 4],
    a: [*const f64; 3],
    b: *const f64,
    range: std::ops::Range<usize>,
) {
    if range.is_empty() {
        return;
    }
    let [
        [mut s00, mut s01, mut s02],
        [mut s10, mut s11, mut s12],
        [mut s20, mut s21, mut s22],
        [mut s30, mut s31, mut s32],
    ] = *s;
    // SAFETY: the caller guarantees the reads (byte offsets 32·p for p in `range`, from each
    // of the four bases) and the CPU features; the loop writes only the named registers.
    unsafe {
        asm!(
            "2:",
            "vmovupd ymm12, ymmword ptr [{a0} + {x}]",
            "vmovupd ymm13, ymmword ptr [{a1} + {x}]",
            "vmovupd ymm14, ymmword ptr [{a2} + {x}]",
            "vbroadcastsd ymm15, qword ptr [{b} + {x}]",
            "vfmadd231pd ymm0, ymm12, ymm15",
            "vfmadd231pd ymm1, ymm13, ymm15",
            "vfmadd231pd ymm2, ymm14, ymm15",
            "vbroadcastsd ymm15, qword ptr [{b} + {x} + 8]",
            "vfmadd231pd ymm3, ymm12, ymm15",
            "vfmadd231pd ymm4, ymm13, ymm15",
            "vfmadd231pd ymm5, ymm14, ymm15",
            "vbroadcastsd ymm15, qword ptr [{b} + {x} + 16]",
            "vfmadd231pd ymm6, ymm12, ymm15",
            "vfmadd231pd ymm7, ymm13, ymm15",
            "vfmadd231pd ymm8, ymm14, ymm15",
            "vbroadcastsd ymm15, qword ptr [{b} + {x} + 24]",
            "vfmadd231pd ymm9, ymm12, ymm15",
            "vfmadd231pd ymm10, ymm13, ymm15",
            "vfmadd231pd ymm11, ymm14, ymm15",
            "add {x}, 32",
            "cmp {x}, {end}",
            "jne 2b",
            a0 = in(reg) a[0],
            a1 = in(reg) a[1],
            a2 = in(reg) a[2],
            b = in(reg) b,
            x = inout(reg) 32 * range.start => _,
            end = in(reg) 32 * range.end,
            inout("ymm0") s00,
            inout("ymm1") s01,
            inout("ymm2") s02,
            inout("ymm3") s10,
            inout("ymm4") s11,
            inout("ymm5") s12,
            inout("ymm6") s20,
            inout("ymm7") s21,
            inout("ymm8") s22,
            inout("ymm9") s30,
            inout("ymm10") s31,
            inout("ymm11") s32,
            out("ymm12") _,
            out("ymm13") _,
            out("ymm14") _,
            out("ymm15") _,
            options(nostack, readonly),
        );
    }
    *s = [
        [s00, s01, s02],
        [s10, s11, s12],
        [s20, s21, s22],
        [s30, s31, s32],
    ];
}

/// [`packed_tile`] for `NV` vectors of four rows (`FULL`: all `4·NV` rows below n).
///
/// # Safety
/// The CPU must support AVX2 and FMA, and `packed_tile`'s assertion must hold for `a` (n × n)
/// and `pk` (the panels of n rows).
#[allow(clippy::needless_range_loop, clippy::too_many_arguments)] // as in `super::tile`
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn ptile<const NV: usize, const FULL: bool>(
    a: *mut f64,
    pk: *mut f64,
    n: usize,
    i: usize,
    rows: usize,
    j: usize,
    k: usize,
    solve: Option<(&[f64; W], &[[f64; W]; W])>,
) {
    let m = row_masks::<NV>(rows);
    // The tile's panels i/4 .. i/4 + NV (rows i.. below n, columns up to i + 4 > k: all
    // their lanes readable, those beyond row n zero) and the group's two panels j/4, j/4 + 1
    // (rows j..j+8 ≤ n, columns up to j + 4 ≥ k).
    let pa: [*const f64; 3] =
        std::array::from_fn(|h| pk.cast_const().wrapping_add(panel(i / 4 + h.min(NV - 1))));
    let mut acc = [[[_mm256_setzero_pd(); NV]; 4]; 2];
    for (half, acc_h) in acc.iter_mut().enumerate() {
        let pb = pk.cast_const().wrapping_add(panel(j / 4 + half));
        if NV == 3 {
            // SAFETY: `[[__m256d; NV]; 4]` is `[[__m256d; 3]; 4]` here.
            let s3: &mut [[__m256d; 3]; 4] =
                unsafe { &mut *(acc_h as *mut [[__m256d; NV]; 4]).cast() };
            // SAFETY: columns 0..k of the three panels and of panel j/4 + half, as above.
            unsafe { sums_3x4(s3, pa, pb, 0..k) };
            continue;
        }
        for p in 0..k {
            let mut v = [_mm256_setzero_pd(); NV];
            for h in 0..NV {
                // SAFETY: column p < k of panel i/4 + h, as above.
                v[h] = unsafe { _mm256_loadu_pd(pa[h].add(4 * p)) };
            }
            for (c, s_c) in acc_h.iter_mut().enumerate() {
                // SAFETY: column p < k of panel j/4 + half, as above.
                let b = _mm256_set1_pd(unsafe { *pb.add(4 * p + c) });
                for h in 0..NV {
                    s_c[h] = _mm256_fmadd_pd(v[h], b, s_c[h]);
                }
            }
        }
    }
    let mut x = [[_mm256_setzero_pd(); NV]; W];
    for (half, acc_h) in acc.iter().enumerate() {
        for (c, acc_c) in acc_h.iter().enumerate() {
            // SAFETY (loads and stores of `a` below): column j + c < n, rows i + 4h + lane,
            // those at or beyond i + rows masked off (not touched) unless the tile is full.
            let pc = a.cast_const().wrapping_add((j + 4 * half + c) * n + i);
            for h in 0..NV {
                let cv = if FULL {
                    // SAFETY: as above.
                    unsafe { _mm256_loadu_pd(pc.wrapping_add(4 * h)) }
                } else {
                    // SAFETY: as above.
                    unsafe { _mm256_maskload_pd(pc.wrapping_add(4 * h), m[h]) }
                };
                x[4 * half + c][h] = _mm256_sub_pd(cv, acc_c[h]);
            }
        }
    }
    if let Some((inv, blk)) = solve {
        solve_tile(&mut x, inv, blk);
    }
    for (c, x_c) in x.iter().enumerate() {
        let pc = a.wrapping_add((j + c) * n + i);
        for h in 0..NV {
            // SAFETY: as for the loads of `a` above.
            unsafe {
                if FULL {
                    _mm256_storeu_pd(pc.wrapping_add(4 * h), x_c[h]);
                } else {
                    _mm256_maskstore_pd(pc.wrapping_add(4 * h), m[h], x_c[h]);
                }
            }
        }
        if solve.is_some() {
            for h in 0..NV {
                // SAFETY: column j + c < j + W ≤ i + 4 of panel i/4 + h (solved tiles lie
                // below the group's block); lanes beyond row n masked off (they stay zero).
                unsafe {
                    let pp = pk.wrapping_add(panel(i / 4 + h) + 4 * (j + c));
                    if FULL {
                        _mm256_storeu_pd(pp, x_c[h]);
                    } else {
                        _mm256_maskstore_pd(pp, m[h], x_c[h]);
                    }
                }
            }
        }
    }
}
#[target_feature(enable = "avx2,fma")]
pub fn forward(l: &[f64], n: usize, b: &mut [f64]) {
    forward_blocked::<1>(l, n, 0, [b]);
}
#[target_feature(enable = "avx2,fma")]
pub fn forward2(l: &[f64], n: usize, b1: &mut [f64], b2: &mut [f64]) {
    forward_blocked::<2>(l, n, 0, [b1, b2]);
}
/// The portable forward sweeps compiled for AVX2 + FMA: the bits [`forward`] and [`forward2`]
/// must match (tested).
#[cfg(test)]
#[target_feature(enable = "avx2,fma")]
pub fn forward_reference(l: &[f64], n: usize, b: &mut [f64]) {
    super::forward_kernel::<true>(l, n, b);
}
#[cfg(test)]
#[target_feature(enable = "avx2,fma")]
pub fn forward2_reference(l: &[f64], n: usize, b1: &mut [f64], b2: &mut [f64]) {
    super::forward2_kernel::<true>(l, n, b1, b2);
}

/// [`super::forward_kernel`] for `R` right-hand sides at once, by blocks of four columns: the
/// block's 4 × 4 triangle swept as the kernel sweeps it, then each row below takes the block's
/// four updates in column order with its running value in a register (loaded and stored once
/// per block, not once per column), four rows a vector. Per entry the same fused
/// multiply-adds in the same order as the kernel compiled for FMA (tested bit for bit).
/// The sweep starts at column `start`: entries above it are taken as zero and left alone
/// (as the full sweep would leave zeros; [`chol_inverse`] solves for the columns of L⁻¹).
#[allow(clippy::needless_range_loop)] // as in `super::tile`
#[target_feature(enable = "avx2,fma")]
fn forward_blocked<const R: usize>(l: &[f64], n: usize, start: usize, mut b: [&mut [f64]; R]) {
    assert!(
        l.len() >= n * n && b.iter().all(|v| v.len() >= n),
        "buffers too small"
    );
    let mut j = start;
    while j + 4 <= n {
        let mut z = [[0.0f64; 4]; R];
        for t in 0..4 {
            let jj = j + t;
            let d = l[jj + jj * n];
            for (r, v) in b.iter_mut().enumerate() {
                let y = v[jj] / d;
                v[jj] = y;
                z[r][t] = y;
                for i in jj + 1..j + 4 {
                    v[i] = (-l[i + jj * n]).mul_add(y, v[i]);
                }
            }
        }
        let mut zv = [[_mm256_setzero_pd(); 4]; R];
        for r in 0..R {
            for t in 0..4 {
                zv[r][t] = _mm256_set1_pd(z[r][t]);
            }
        }
        let mut i = j + 4;
        while i + 4 <= n {
            let mut lv = [_mm256_setzero_pd(); 4];
            for t in 0..4 {
                // SAFETY: rows i..i+4 ≤ n of column j + t < n, inside the asserted n × n.
                lv[t] = unsafe { _mm256_loadu_pd(l.as_ptr().add(i + (j + t) * n)) };
            }
            for (r, v) in b.iter_mut().enumerate() {
                let p = v.as_mut_ptr().wrapping_add(i);
                // SAFETY: entries i..i+4 ≤ n of a right-hand side of length ≥ n.
                let mut x = unsafe { _mm256_loadu_pd(p) };
                for t in 0..4 {
                    // −l·z + x, one rounding: the kernel's `madd(−l, z, x)`.
                    x = _mm256_fnmadd_pd(lv[t], zv[r][t], x);
                }
                // SAFETY: as for the load.
                unsafe { _mm256_storeu_pd(p, x) };
            }
            i += 4;
        }
        for i in i..n {
            for (r, v) in b.iter_mut().enumerate() {
                let mut x = v[i];
                for t in 0..4 {
                    x = (-l[i + (j + t) * n]).mul_add(z[r][t], x);
                }
                v[i] = x;
            }
        }
        j += 4;
    }
    for jj in j..n {
        let d = l[jj + jj * n];
        for v in &mut b {
            let y = v[jj] / d;
            v[jj] = y;
            for i in jj + 1..n {
                v[i] = (-l[i + jj * n]).mul_add(y, v[i]);
            }
        }
    }
}
/// [`super::chol_inverse`]: Z = L⁻¹ ([`factor_inverse`]), then ZᵀZ as the portable kernel
/// forms it.
#[target_feature(enable = "avx2,fma")]
pub fn chol_inverse(l: &[f64], n: usize, out: &mut [f64], work: &mut [f64]) {
    factor_inverse(l, n, work);
    inverse_from_factor_inverse(n, out, &work[..n * n]);
}

/// [`super::inverse_from_factor_inverse`] on AVX2: for each column i of the output, four
/// columns j share the loads of column i of Z as there, and their four reductions and tails
/// then run in the vector lanes, one column per lane, instead of one after another (the
/// portable body spent most of its time there: the average dot product is n/3 long). Per
/// entry the same fused multiply-adds and additions in the same order (tested bit for bit);
/// a block with fewer than four columns left repeats its last one and stores only its own.
#[allow(clippy::needless_range_loop)] // lanes and columns index as in the portable body
#[target_feature(enable = "avx2,fma")]
pub fn inverse_from_factor_inverse(n: usize, out: &mut [f64], z: &[f64]) {
    assert!(z.len() >= n * n && out.len() >= n * n, "buffers too small");
    for i in 0..n {
        let len = n - i;
        let full = len / 8 * 8;
        // SAFETY: column i from its diagonal, entries i·n + i .. i·n + n ≤ n².
        let vp = unsafe { z.as_ptr().add(i * n + i) };
        let mut j = 0;
        while j <= i {
            let count = (i + 1 - j).min(4);
            let mut cols = [j; 4];
            let mut cp = [vp; 4];
            for r in 0..4 {
                cols[r] = j + r.min(count - 1);
                // SAFETY: column cols[r] < n from row i: entries up to cols[r]·n + n ≤ n².
                cp[r] = unsafe { z.as_ptr().add(cols[r] * n + i) };
            }
            let mut lo = [_mm256_setzero_pd(); 4];
            let mut hi = [_mm256_setzero_pd(); 4];
            let mut m = 0;
            while m < full {
                // SAFETY: m + 8 ≤ len, inside each column's n − i entries from row i.
                unsafe {
                    let v0 = _mm256_loadu_pd(vp.add(m));
                    let v1 = _mm256_loadu_pd(vp.add(m + 4));
                    for r in 0..4 {
                        lo[r] = _mm256_fmadd_pd(v0, _mm256_loadu_pd(cp[r].add(m)), lo[r]);
                        hi[r] = _mm256_fmadd_pd(v1, _mm256_loadu_pd(cp[r].add(m + 4)), hi[r]);
                    }
                }
                m += 8;
            }
            let mut tail = _mm256_setzero_pd();
            for m in full..len {
                // SAFETY: m < len, as above.
                unsafe {
                    let x = _mm256_set1_pd(*vp.add(m));
                    let y =
                        _mm256_set_pd(*cp[3].add(m), *cp[2].add(m), *cp[1].add(m), *cp[0].add(m));
                    tail = _mm256_fmadd_pd(x, y, tail);
                }
            }
            // reduce8: ((a0 + a4) + (a1 + a5)) + ((a2 + a6) + (a3 + a7)) + tail, per lane.
            let mut b = [_mm256_setzero_pd(); 4];
            for r in 0..4 {
                b[r] = _mm256_add_pd(lo[r], hi[r]);
            }
            let t01 = _mm256_hadd_pd(b[0], b[1]);
            let t23 = _mm256_hadd_pd(b[2], b[3]);
            let first = _mm256_permute2f128_pd::<0x20>(t01, t23);
            let second = _mm256_permute2f128_pd::<0x31>(t01, t23);
            let sums = _mm256_add_pd(_mm256_add_pd(first, second), tail);
            let mut lanes = [0.0f64; 4];
            // SAFETY: four entries of `lanes`.
            unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), sums) };
            for r in 0..count {
                out[i + cols[r] * n] = lanes[r];
            }
            j += 4;
        }
    }
}
/// [`super::factor_inverse`]: the columns of Z = L⁻¹ four at a time, each block of four from
/// the first one's diagonal (the later ones' leading zeros stay zero through it), by
/// [`inverse_columns4`]; the last n mod 4 columns by a sweep each. Divides by the diagonal,
/// as [`forward_blocked`] does.
#[target_feature(enable = "avx2,fma")]
pub fn factor_inverse(l: &[f64], n: usize, work: &mut [f64]) {
    blocked_factor_inverse::<false>(l, n, work);
}

/// [`super::factor_inverse_kernel`] compiled for FMA, by the blocks of [`inverse_columns4`]:
/// the bits of the portable kernel, which divides by multiplying with the diagonal's
/// reciprocals (the AVX-512 path's, which has no blocked sweep of its own; AVX2 + FMA is
/// part of every AVX-512 CPU). Tested bit for bit against the portable kernel.
#[target_feature(enable = "avx2,fma")]
pub fn factor_inverse_by_reciprocals(l: &[f64], n: usize, work: &mut [f64]) {
    blocked_factor_inverse::<true>(l, n, work);
}

/// Z = L⁻¹ into `work`: the identity, then [`inverse_columns4`] on each block of four
/// columns, then each of the last n mod 4 columns by a sweep from its own diagonal (the
/// chain of [`forward_blocked`] per entry). `RECIP`: multiply by the diagonal's reciprocals
/// instead of dividing by it.
#[target_feature(enable = "avx2,fma")]
fn blocked_factor_inverse<const RECIP: bool>(l: &[f64], n: usize, work: &mut [f64]) {
    assert!(l.len() >= n * n && work.len() >= n * n, "buffers too small");
    let inv: Vec<f64> = if RECIP {
        (0..n).map(|c| 1.0 / l[c + c * n]).collect()
    } else {
        Vec::new()
    };
    let z = &mut work[..n * n];
    identity(z, n);
    let mut j = 0;
    while j + 4 <= n {
        inverse_columns4::<RECIP>(l, n, j, z, &inv);
        j += 4;
    }
    for c in j..n {
        let zc = &mut z[c * n..c * n + n];
        for m in c..n {
            let v = if RECIP {
                zc[m] * inv[m]
            } else {
                zc[m] / l[m + m * n]
            };
            zc[m] = v;
            for i in m + 1..n {
                zc[i] = (-l[i + m * n]).mul_add(v, zc[i]);
            }
        }
    }
}

/// The n × n identity into `z`.
fn identity(z: &mut [f64], n: usize) {
    z.fill(0.0);
    for j in 0..n {
        z[j + j * n] = 1.0;
    }
}

/// [`super::chol_inverse_kernel`] compiled for FMA ([`factor_inverse_by_reciprocals`], then
/// [`inverse_from_factor_inverse`]): the AVX-512 path's bits at this module's speed.
#[target_feature(enable = "avx2,fma")]
pub fn chol_inverse_by_reciprocals(l: &[f64], n: usize, out: &mut [f64], work: &mut [f64]) {
    assert!(out.len() >= n * n, "buffers too small");
    factor_inverse_by_reciprocals(l, n, work);
    inverse_from_factor_inverse(n, out, &work[..n * n]);
}

/// Columns `j..j + 4` of Z = L⁻¹ (holding the identity's columns on entry), swept from row
/// `j`, with the entries of [`forward_blocked`]: entry (i, c) is the chain of fused
/// multiply-adds `v ← −l_{i,m} · z_{m,c} + v` over m = j, …, i − 1 in order, then `v / l_ii`
/// (with `RECIP`, `v · inv[i]`, the portable kernel's).
/// The order of the work differs: rows go by blocks of eight, top to bottom, and a block
/// first takes all the finished rows above it (m < the block's first row) with its 4 × 8
/// sums in registers, two loads of L and four broadcasts per m for eight multiply-adds
/// (a sweep reloaded and stored every row of the column below at each step of four), then
/// solves its own 8 × 8 triangle. Tested bit for bit against the sweep.
#[allow(clippy::needless_range_loop)] // columns and rows index as in `forward_blocked`
#[target_feature(enable = "avx2,fma")]
fn inverse_columns4<const RECIP: bool>(l: &[f64], n: usize, j: usize, z: &mut [f64], inv: &[f64]) {
    assert!(
        j + 4 <= n && l.len() >= n * n && z.len() >= n * n,
        "buffers too small"
    );
    assert!(!RECIP || inv.len() >= n, "reciprocals missing");
    let zp = z.as_mut_ptr();
    let lp = l.as_ptr();
    let mut i0 = j;
    while i0 + 8 <= n {
        let mut acc = [[_mm256_setzero_pd(); 2]; 4];
        // SAFETY: every index below is (row < n) + (column < n) · n < n², inside both
        // asserted n × n buffers; rows i0..i0 + 8 ≤ n, columns j..j + 4 ≤ n.
        unsafe {
            for r in 0..4 {
                let c = zp.add((j + r) * n + i0);
                acc[r] = [_mm256_loadu_pd(c), _mm256_loadu_pd(c.add(4))];
            }
            for m in j..i0 {
                let lc = lp.add(m * n + i0);
                let (l0, l1) = (_mm256_loadu_pd(lc), _mm256_loadu_pd(lc.add(4)));
                for r in 0..4 {
                    let y = _mm256_set1_pd(*zp.add((j + r) * n + m));
                    acc[r][0] = _mm256_fnmadd_pd(l0, y, acc[r][0]);
                    acc[r][1] = _mm256_fnmadd_pd(l1, y, acc[r][1]);
                }
            }
        }
        // The block's own triangle with the four columns in the lanes: row t's four values
        // divided by l_tt at once, then the rows below it updated, in the sweep's order.
        let mut rows = [_mm256_setzero_pd(); 8];
        for h in 0..2 {
            let t = transpose4([acc[0][h], acc[1][h], acc[2][h], acc[3][h]]);
            rows[4 * h..4 * h + 4].copy_from_slice(&t);
        }
        for t in 0..8 {
            let i = i0 + t;
            let y = if RECIP {
                _mm256_mul_pd(rows[t], _mm256_set1_pd(inv[i]))
            } else {
                _mm256_div_pd(rows[t], _mm256_set1_pd(l[i + i * n]))
            };
            rows[t] = y;
            for s in t + 1..8 {
                rows[s] = _mm256_fnmadd_pd(_mm256_set1_pd(l[i0 + s + i * n]), y, rows[s]);
            }
        }
        for h in 0..2 {
            let t = transpose4([
                rows[4 * h],
                rows[4 * h + 1],
                rows[4 * h + 2],
                rows[4 * h + 3],
            ]);
            for r in 0..4 {
                // SAFETY: rows i0 + 4h .. i0 + 4h + 4 ≤ n of column j + r < n.
                unsafe { _mm256_storeu_pd(zp.add((j + r) * n + i0 + 4 * h), t[r]) };
            }
        }
        i0 += 8;
    }
    for i in i0..n {
        let d = l[i + i * n];
        for r in 0..4 {
            let c = (j + r) * n;
            let mut v = z[c + i];
            for m in j..i {
                v = (-l[i + m * n]).mul_add(z[c + m], v);
            }
            z[c + i] = if RECIP { v * inv[i] } else { v / d };
        }
    }
}

/// [`super::weighted_row_sums`]: four rows at a time, each 4 × 4 block of them transposed so
/// that a lane holds one row's running sum (a block may reach into the next row or the
/// slack; those columns are not added); rows beyond a multiple of four by the portable loop.
/// The same products and additions in the same order per row.
#[target_feature(enable = "avx2,fma")]
pub fn weighted_row_sums(rows: &[f64], width: usize, w: &[f64], out: &mut [f64]) {
    let k = w.len();
    assert!(
        k <= width && rows.len() >= out.len() * width + super::ROW_SUMS_SLACK,
        "bad shapes"
    );
    let groups = out.len() / 4;
    for g in 0..groups {
        let base = g * 4 * width;
        let mut acc = _mm256_setzero_pd();
        let mut l0 = 0;
        while l0 < k {
            // SAFETY: row 4g + 3 < out.len() from column l0 < k ≤ width, four entries: at
            // most (out.len() − 1) · width + width + 3 < the asserted length.
            let block = unsafe {
                let p = rows.as_ptr().add(base + l0);
                [
                    _mm256_loadu_pd(p),
                    _mm256_loadu_pd(p.add(width)),
                    _mm256_loadu_pd(p.add(2 * width)),
                    _mm256_loadu_pd(p.add(3 * width)),
                ]
            };
            let cols = transpose4(block);
            for (c, col) in cols.iter().enumerate().take(k - l0) {
                acc = _mm256_add_pd(acc, _mm256_mul_pd(_mm256_set1_pd(w[l0 + c]), *col));
            }
            l0 += 4;
        }
        // SAFETY: entries 4g..4g + 4 ≤ out.len().
        unsafe { _mm256_storeu_pd(out.as_mut_ptr().add(4 * g), acc) };
    }
    super::weighted_row_sums_kernel(
        &rows[groups * 4 * width..],
        width,
        w,
        &mut out[groups * 4..],
    );
}

/// The 4 × 4 transpose of four vectors: lane r of output t is lane t of input r.
#[inline(always)]
fn transpose4(a: [__m256d; 4]) -> [__m256d; 4] {
    // SAFETY: register shuffles only; AVX is enabled in every caller.
    unsafe {
        let t0 = _mm256_unpacklo_pd(a[0], a[1]);
        let t1 = _mm256_unpackhi_pd(a[0], a[1]);
        let t2 = _mm256_unpacklo_pd(a[2], a[3]);
        let t3 = _mm256_unpackhi_pd(a[2], a[3]);
        [
            _mm256_permute2f128_pd::<0x20>(t0, t2),
            _mm256_permute2f128_pd::<0x20>(t1, t3),
            _mm256_permute2f128_pd::<0x31>(t0, t2),
            _mm256_permute2f128_pd::<0x31>(t1, t3),
        ]
    }
}

/// The former [`factor_inverse`]: each block of four columns by one blocked forward sweep
/// ([`forward_blocked`]). The reference [`inverse_columns4`] must match bit for bit.
#[target_feature(enable = "avx2,fma")]
pub fn factor_inverse_reference(l: &[f64], n: usize, work: &mut [f64]) {
    assert!(work.len() >= n * n, "buffers too small");
    let z = &mut work[..n * n];
    identity(z, n);
    let mut j = 0;
    for block in z.chunks_mut(4 * n.max(1)) {
        if let Ok([a, b, c, d]) =
            <[&mut [f64]; 4]>::try_from(block.chunks_mut(n).collect::<Vec<_>>())
        {
            forward_blocked::<4>(l, n, j, [a, b, c, d]);
        } else {
            for (t, col) in block.chunks_mut(n).enumerate() {
                forward_blocked::<1>(l, n, j + t, [col]);
            }
        }
        j += 4;
    }
}

/// The former [`inverse_from_factor_inverse`] (the portable body compiled for AVX2 + FMA),
/// the reference of the bit-for-bit test.
#[target_feature(enable = "avx2,fma")]
pub fn inverse_from_factor_inverse_reference(n: usize, out: &mut [f64], z: &[f64]) {
    super::inverse_from_factor_inverse::<true>(n, out, z);
}
#[target_feature(enable = "avx2,fma")]
pub fn lower_mul<const R: usize>(
    z: &[f64],
    stride: usize,
    n: usize,
    k: [&[f64]; R],
    out: [&mut [f64]; R],
) {
    match R {
        1 => lower_mul_blocked::<R, 8>(z, stride, n, k, out),
        2 => lower_mul_blocked::<R, 4>(z, stride, n, k, out),
        3 | 4 => lower_mul_blocked::<R, 2>(z, stride, n, k, out),
        _ => lower_mul_blocked::<R, 1>(z, stride, n, k, out),
    }
}
/// [`super::lower_mul_kernel`] for `R` vectors and `4·V` rows per block, with the block's
/// `R · V` running sums in registers (`R · V` = 8: enough independent chains for two FMA
/// units); the same fused multiply-adds in the same order per entry (tested bit for bit).
#[allow(clippy::needless_range_loop)] // as in `super::tile`
#[target_feature(enable = "avx2,fma")]
pub(super) fn lower_mul_blocked<const R: usize, const V: usize>(
    z: &[f64],
    stride: usize,
    n: usize,
    k: [&[f64]; R],
    out: [&mut [f64]; R],
) {
    let t = 4 * V;
    super::portable::check_lower_mul(z, stride, n, t, &k, &out);
    let mut i0 = 0;
    while i0 < n {
        let mut acc = [[_mm256_setzero_pd(); V]; R];
        for j in 0..(i0 + t).min(n) {
            // SAFETY: rows i0..i0 + t ≤ stride of column j < n, inside the asserted
            // stride × n buffer.
            let p = unsafe { z.as_ptr().add(j * stride + i0) };
            let mut col = [_mm256_setzero_pd(); V];
            for v in 0..V {
                // SAFETY: as above.
                col[v] = unsafe { _mm256_loadu_pd(p.add(4 * v)) };
            }
            for r in 0..R {
                let kj = _mm256_set1_pd(k[r][j]);
                for v in 0..V {
                    acc[r][v] = _mm256_fmadd_pd(col[v], kj, acc[r][v]);
                }
            }
        }
        let m = t.min(n - i0);
        for r in 0..R {
            if m == t {
                // A whole block is stored in place. The copy through a buffer below is a
                // memcpy call (its length is known only at run time) whose loads wait on the
                // stores just made: 6 % of a 10-D Rosenbrock run's samples against the
                // products' own 13 % (`perf`, a Zen 5 EPYC on its AVX-512 path).
                let o = &mut out[r][i0..i0 + t];
                for v in 0..V {
                    // SAFETY: 4·v + 4 ≤ 4·V = t = o.len().
                    unsafe { _mm256_storeu_pd(o.as_mut_ptr().add(4 * v), acc[r][v]) };
                }
                continue;
            }
            let mut buf = [0.0f64; 32];
            for v in 0..V {
                // SAFETY: 4·V ≤ 32 entries of `buf`.
                unsafe { _mm256_storeu_pd(buf.as_mut_ptr().add(4 * v), acc[r][v]) };
            }
            out[r][i0..i0 + m].copy_from_slice(&buf[..m]);
        }
        i0 += t;
    }
}
#[target_feature(enable = "avx2,fma")]
pub fn exp_neg(v: &mut [f64]) {
    super::exp_neg_kernel::<true>(v);
}
#[target_feature(enable = "avx2,fma")]
pub fn backward(l: &[f64], n: usize, b: &mut [f64]) {
    super::backward_kernel::<true>(l, n, b);
}
