//! The kernels in plain Rust, generic over fused multiply-adds (`FMA`): the portable build,
//! and the bodies the AVX2 and AVX-512 builds compile with FMA where they have no hand-written
//! twin.

use super::*;

/// Dot product with eight independent accumulators, so the compiler may vectorize it (a single
/// accumulator fixes the summation order and forbids SIMD).
#[inline(always)]
pub(super) fn dot_kernel<const FMA: bool>(a: &[f64], b: &[f64]) -> f64 {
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
    reduce8(&acc, tail)
}

/// [`dot_kernel`]'s reduction of its eight partial sums and the tail, in its fixed order.
#[inline(always)]
fn reduce8(acc: &[f64; 8], tail: f64) -> f64 {
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// `R` rows' eight partial sums over the chunks of eight, as [`dot_kernel`] forms them.
#[inline(always)]
fn partial_sums<const FMA: bool, const R: usize>(rows: [&[f64]; R], v: &[f64]) -> [[f64; 8]; R] {
    let mut acc = [[0.0f64; 8]; R];
    let chunks = v.len() / 8;
    for c in 0..chunks {
        let vc = &v[c * 8..c * 8 + 8];
        for (a, row) in acc.iter_mut().zip(&rows) {
            let rc = &row[c * 8..c * 8 + 8];
            for t in 0..8 {
                a[t] = madd::<FMA>(rc[t], vc[t], a[t]);
            }
        }
    }
    acc
}

/// [`dot_kernel`] of each row of the row-major n × n `m` with `v`, four rows at a time so their
/// sums overlap; every row's bits are its `dot_kernel`'s.
#[inline(always)]
pub(super) fn row_dots_kernel<const FMA: bool>(m: &[f64], n: usize, v: &[f64], out: &mut [f64]) {
    let v = &v[..n];
    let full = n / 8 * 8;
    let finish = |a: &[f64; 8], row: &[f64]| {
        let mut tail = 0.0;
        for (x, y) in row[full..].iter().zip(&v[full..]) {
            tail = madd::<FMA>(*x, *y, tail);
        }
        reduce8(a, tail)
    };
    let row = |i: usize| &m[i * n..i * n + n];
    let mut i = 0;
    while i + 4 <= n {
        let rows = [row(i), row(i + 1), row(i + 2), row(i + 3)];
        let acc = partial_sums::<FMA, 4>(rows.map(|r| &r[..full]), &v[..full]);
        for r in 0..4 {
            out[i + r] = finish(&acc[r], rows[r]);
        }
        i += 4;
    }
    while i < n {
        let acc = partial_sums::<FMA, 1>([&row(i)[..full]], &v[..full]);
        out[i] = finish(&acc[0], row(i));
        i += 1;
    }
}

/// Columns per step of the factorization (a column group).
pub(super) const W: usize = 8;

/// Whether a pivot (before its square root) lets the factorization go on.
#[inline(always)]
pub(super) fn pivot_ok(d: f64) -> bool {
    d > 0.0 && d != f64::INFINITY
}

/// Factors the `w × w` diagonal block of the group at column `j` in place (its earlier columns
/// already subtracted), right-looking; fills `inv` with the reciprocals of its diagonal and
/// `blk[c][q]` with `L[j+q][j+c]` (the block, for the in-register solves below it).
#[inline(always)]
pub(super) fn factor_diagonal_block<const FMA: bool>(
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
pub(super) fn tile<const FMA: bool, const MR: usize, const FULL: bool>(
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
pub(super) fn last_group_update<const FMA: bool>(a: &mut [f64], n: usize, j: usize, w: usize) {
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

/// [`cholesky_kernel`]'s `HAND`: the portable tiles.
pub(super) const HAND_NONE: u8 = 0;
/// [`cholesky_kernel`]'s `HAND`: the AVX2 tile (only in the AVX2 build).
pub(super) const HAND_AVX2: u8 = 1;
/// [`cholesky_kernel`]'s `HAND`: the AVX-512 tile and diagonal block (only in the AVX-512
/// build).
pub(super) const HAND_AVX512: u8 = 2;

/// Left-looking Cholesky by groups of `W` columns: each group first receives all earlier
/// columns' contributions in `MR × W` register tiles (where nearly all of the n³/3 flops go,
/// with a long inner loop and one store per entry), then its diagonal block is factored and
/// the rows below are solved against it while still in registers.
///
/// `HAND` swaps in a hand-written tile with the same operations in the same order (so the
/// same bits): [`HAND_AVX512`] in the AVX-512 build (the portable tile's 24 × 8 accumulators
/// are not kept in registers by the compiler), [`HAND_AVX2`] in the AVX2 build (its tile
/// only), [`HAND_NONE`] for the portable tiles.
#[inline(always)]
pub(super) fn cholesky_kernel<const FMA: bool, const MR: usize, const HAND: u8>(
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
            if HAND == HAND_AVX512 {
                avx512::x512_tile(a, n, j, w, j, w, j, None);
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
            any_tile::<FMA, MR, HAND>(a, n, i, r, j, j, None);
            i += r;
        }
        if !any_factor_block::<FMA, HAND>(a, n, j, &mut inv, &mut blk) {
            return false;
        }
        let mut i = j + W;
        while i < j + head {
            // Already updated: the solve alone (no earlier columns to subtract).
            let r = MR.min(j + head - i);
            any_tile::<FMA, MR, HAND>(a, n, i, r, j, 0, Some((&inv, &blk)));
            i += r;
        }
        let mut i = j + head;
        while i < n {
            let r = MR.min(n - i);
            any_tile::<FMA, MR, HAND>(a, n, i, r, j, j, Some((&inv, &blk)));
            i += r;
        }
        j += W;
    }
    true
}

/// [`factor_diagonal_block`] of a full group, or in the AVX-512 build its in-register twin
/// (same operations, same order, so the same bits).
#[inline(always)]
pub(super) fn any_factor_block<const FMA: bool, const HAND: u8>(
    a: &mut [f64],
    n: usize,
    j: usize,
    inv: &mut [f64; W],
    blk: &mut [[f64; W]; W],
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if HAND == HAND_AVX512 {
        assert!(j + W <= n && a.len() >= n * n, "block out of range");
        // SAFETY: only the AVX-512 build (`avx512::cholesky512`, run only where `level`
        // detected AVX-512F) calls this; the assertion keeps the block's rows and columns
        // j..j+W inside the n × n buffer.
        return unsafe { avx512::factor_block(a.as_mut_ptr(), n, j, inv, blk) };
    }
    factor_diagonal_block::<FMA>(a, n, j, W, inv, blk)
}

/// [`tile`], or in the AVX-512 build its hand-written twin (same operations, same order).
#[inline(always)]
pub(super) fn any_tile<const FMA: bool, const MR: usize, const HAND: u8>(
    a: &mut [f64],
    n: usize,
    i: usize,
    rows: usize,
    j: usize,
    k: usize,
    solve: Option<(&[f64; W], &[[f64; W]; W])>,
) {
    #[cfg(target_arch = "x86_64")]
    if HAND == HAND_AVX512 {
        avx512::x512_tile(a, n, i, rows, j, W, k, solve);
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if HAND == HAND_AVX2 {
        avx2::x2_tile(a, n, i, rows, j, k, solve);
        return;
    }
    if rows == MR {
        tile::<FMA, MR, true>(a, n, i, rows, j, k, solve);
    } else {
        tile::<FMA, MR, false>(a, n, i, rows, j, k, solve);
    }
}

#[inline(always)]
pub(super) fn forward_kernel<const FMA: bool>(l: &[f64], n: usize, b: &mut [f64]) {
    for j in 0..n {
        let col = &l[j * n..j * n + n];
        let z = b[j] / col[j];
        b[j] = z;
        for (bi, li) in b[j + 1..n].iter_mut().zip(&col[j + 1..n]) {
            *bi = madd::<FMA>(-li, z, *bi);
        }
    }
}

/// [`super::chol_inverse`]: Z = L⁻¹ ([`factor_inverse_kernel`]), then the lower triangle of
/// ZᵀZ ([`inverse_from_factor_inverse`]).
#[inline(always)]
pub(super) fn chol_inverse_kernel<const FMA: bool>(
    l: &[f64],
    n: usize,
    out: &mut [f64],
    z: &mut [f64],
) {
    assert!(out.len() >= n * n, "buffers too small");
    factor_inverse_kernel::<FMA>(l, n, z);
    inverse_from_factor_inverse::<FMA>(n, out, z);
}

/// [`super::factor_inverse`]: Z = L⁻¹ by forward sweeps from each column's diagonal, by the
/// diagonal's reciprocal, so no division waits in the sweep.
#[inline(always)]
pub(super) fn factor_inverse_kernel<const FMA: bool>(l: &[f64], n: usize, z: &mut [f64]) {
    assert!(l.len() >= n * n && z.len() >= n * n, "buffers too small");
    let inv: Vec<f64> = (0..n).map(|c| 1.0 / l[c + c * n]).collect();
    for j in 0..n {
        let zc = &mut z[j * n..j * n + n];
        zc.fill(0.0);
        zc[j] = 1.0;
        for c in j..n {
            let col = &l[c * n..c * n + n];
            let v = zc[c] * inv[c];
            zc[c] = v;
            for (bi, li) in zc[c + 1..n].iter_mut().zip(&col[c + 1..n]) {
                *bi = madd::<FMA>(-li, v, *bi);
            }
        }
    }
}

/// The layout [`lower_mul_kernel`] and the AVX2 kernel rely on: Z holds `n` columns of
/// `stride` rows, `stride` a multiple of the row block `t`, and every vector at least `n` long.
pub(super) fn check_lower_mul<const R: usize>(
    z: &[f64],
    stride: usize,
    n: usize,
    t: usize,
    k: &[&[f64]; R],
    out: &[&mut [f64]; R],
) {
    assert!(
        stride >= n
            && stride.is_multiple_of(t)
            && z.len() >= stride * n
            && k.iter().all(|v| v.len() >= n)
            && out.iter().all(|v| v.len() >= n),
        "buffers too small"
    );
}

/// [`super::lower_mul`] for `R` vectors, `T` rows of the product at a time: each block's
/// `R · T` running sums stay in registers while the columns of Z stream past, one load of
/// each column's `T` entries for all `R` vectors. Entry i of a product is the chain
/// `madd(Z_ij, k_j, ·)` over j = 0, 1, … in order, starting from 0, whatever `R` and `T`
/// are: the columns past i add `0 · k_j`, which leaves a finite sum as it was.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lanes index as in `dot_kernel`
pub(super) fn lower_mul_kernel<const FMA: bool, const R: usize, const T: usize>(
    z: &[f64],
    stride: usize,
    n: usize,
    k: [&[f64]; R],
    out: [&mut [f64]; R],
) {
    check_lower_mul(z, stride, n, T, &k, &out);
    let mut i0 = 0;
    while i0 < n {
        let mut acc = [[0.0f64; T]; R];
        for j in 0..(i0 + T).min(n) {
            let at = j * stride + i0;
            let col: &[f64; T] = z[at..at + T].try_into().expect("T entries");
            for r in 0..R {
                let kj = k[r][j];
                for t in 0..T {
                    acc[r][t] = madd::<FMA>(col[t], kj, acc[r][t]);
                }
            }
        }
        let m = T.min(n - i0);
        for r in 0..R {
            if m == T {
                // A copy of constant length is inlined; one of length `m` is a memcpy call.
                out[r][i0..i0 + T].copy_from_slice(&acc[r]);
            } else {
                out[r][i0..i0 + m].copy_from_slice(&acc[r][..m]);
            }
        }
        i0 += T;
    }
}

/// The lower triangle of `ZᵀZ` for lower-triangular Z (n × n, column-major): for each
/// column i, its part from the diagonal down against the same rows of the columns j ≤ i,
/// four columns at a time so that they share the loads of column i.
#[inline(always)]
pub(super) fn inverse_from_factor_inverse<const FMA: bool>(n: usize, out: &mut [f64], z: &[f64]) {
    let z = &z[..n * n];
    for i in 0..n {
        let v = &z[i * n + i..i * n + n];
        let mut j = 0;
        while j + 4 <= i + 1 {
            let cols: [&[f64]; 4] = std::array::from_fn(|r| &z[(j + r) * n + i..(j + r) * n + n]);
            let d = dots4::<FMA>(v, cols);
            for (r, d) in d.into_iter().enumerate() {
                out[i + (j + r) * n] = d;
            }
            j += 4;
        }
        for j in j..=i {
            out[i + j * n] = dot_kernel::<FMA>(v, &z[j * n + i..j * n + n]);
        }
    }
}

/// The dot products of `v` with four vectors of its length, eight partial sums each, `v`
/// loaded once for all four.
#[allow(clippy::needless_range_loop)] // lanes and columns index as in `dot_kernel`
#[inline(always)]
fn dots4<const FMA: bool>(v: &[f64], c: [&[f64]; 4]) -> [f64; 4] {
    let len = v.len();
    let full = len / 8 * 8;
    let mut acc = [[0.0f64; 8]; 4];
    let mut m = 0;
    while m < full {
        let vc = &v[m..m + 8];
        for (a, col) in acc.iter_mut().zip(&c) {
            let cc = &col[m..m + 8];
            for t in 0..8 {
                a[t] = madd::<FMA>(vc[t], cc[t], a[t]);
            }
        }
        m += 8;
    }
    // A loop, not `array::from_fn`: a closure would not inherit the caller's target features,
    // and its fused multiply-adds would become library calls.
    let mut out = [0.0; 4];
    for r in 0..4 {
        let mut tail = 0.0;
        for (x, y) in v[full..].iter().zip(&c[r][full..len]) {
            tail = madd::<FMA>(*x, *y, tail);
        }
        out[r] = reduce8(&acc[r], tail);
    }
    out
}

/// Two forward solves in one sweep over L, each column loaded once for both right-hand sides.
#[inline(always)]
pub(super) fn forward2_kernel<const FMA: bool>(
    l: &[f64],
    n: usize,
    b1: &mut [f64],
    b2: &mut [f64],
) {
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
pub(super) fn backward_kernel<const FMA: bool>(l: &[f64], n: usize, b: &mut [f64]) {
    for i in (0..n).rev() {
        let col = &l[i * n..i * n + n];
        let s = b[i] - dot_kernel::<FMA>(&col[i + 1..n], &b[i + 1..n]);
        b[i] = s / col[i];
    }
}
/// The constants of the vectorized exp, shared by the scalar kernel and the AVX-512 one so
/// that both keep the same bits: `exp(x) = 2^m · e^r`, `m = round(x·log2 e)` by the magic-number
/// trick, `r = x − m·ln 2` in two parts (Cody–Waite), `e^r` by its Taylor polynomial.
pub(crate) mod exp_consts {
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

/// [`super::weighted_row_sums`]: each row's sum in the order of its entries, every product
/// rounded before its addition.
#[inline(always)]
pub(super) fn weighted_row_sums_kernel(rows: &[f64], width: usize, w: &[f64], out: &mut [f64]) {
    if width == 0 {
        out.fill(0.0);
        return;
    }
    for (o, row) in out.iter_mut().zip(rows.chunks_exact(width)) {
        let mut q = 0.0;
        for (d, t) in row.iter().zip(w) {
            q += t * d;
        }
        *o = q;
    }
}
