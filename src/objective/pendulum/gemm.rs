//! The one matrix product the agent needs, `C ← A·B (+ C)`, allocation-free.
//!
//! Every product in the networks is arranged so that B's rows and C's rows are contiguous
//! while A may have any strides (A is only read one element at a time and broadcast). With
//! activations stored feature-major (a row per unit, the batch of 64 along the row), the
//! forward pass, the input gradients and the weight gradients all fit that form (see
//! `layers.rs`), and a row of B or C is exactly the 64-sample batch: four AVX-512 vectors.
//!
//! The kernel is chosen at run time by CPU feature detection (AVX-512, else AVX2 + FMA, else
//! the baseline target), so one binary runs everywhere and fast where it can. It replaced `matrixmultiply`'s sgemm, which
//! was as fast on these shapes but allocates its packing buffers on every call (see
//! `cargo bench --bench ddpg -- gemm`).

/// A read-only strided matrix view: element (i, j) is `data[i * rs + j * cs]`.
#[derive(Clone, Copy)]
pub struct View<'a> {
    pub data: &'a [f32],
    pub rs: usize,
    pub cs: usize,
}

impl<'a> View<'a> {
    /// Row-major with `cols` columns.
    pub fn rows(data: &'a [f32], cols: usize) -> View<'a> {
        View {
            data,
            rs: cols,
            cs: 1,
        }
    }

    /// The transpose of a row-major matrix with `cols` columns.
    pub fn transposed(data: &'a [f32], cols: usize) -> View<'a> {
        View {
            data,
            rs: 1,
            cs: cols,
        }
    }

    fn fits(&self, rows: usize, cols: usize) -> bool {
        rows == 0 || cols == 0 || (rows - 1) * self.rs + (cols - 1) * self.cs < self.data.len()
    }
}

/// The environment variable that picks a kernel path.
pub use crate::simd::KERNEL_ENV;
/// Which kernel runs: the crate's one SIMD dispatch ([`crate::simd`]): hand-written AVX-512
/// tiles (4 rows × 64 columns), hand-written AVX2 + FMA tiles (6 rows × 16 columns), or the
/// portable tiles for the baseline target.
pub use crate::simd::Path as Kernel;

fn supported(k: Kernel) -> bool {
    k.supported()
}

/// The kernel in use: the fastest this CPU supports, or the one [`KERNEL_ENV`] asks for
/// (decided once per process).
pub fn kernel() -> Kernel {
    crate::simd::path()
}

/// `C[m×n] ← A[m×k]·B[k×n]`, or `C ← C + A·B` with `accumulate`. B and C are row-major with
/// row strides `ldb ≥ n` and `ldc ≥ n`.
#[allow(clippy::too_many_arguments)]
pub fn gemm(
    m: usize,
    k: usize,
    n: usize,
    a: View<'_>,
    b: &[f32],
    ldb: usize,
    c: &mut [f32],
    ldc: usize,
    accumulate: bool,
) {
    gemm_with(kernel(), m, k, n, a, b, ldb, c, ldc, accumulate);
}

/// [`gemm`] with the AVX2 path's former kernel (the portable tiles built for AVX2 + FMA: the
/// same bits as today's AVX2 tiles, slower), for the benchmark's comparison; false (nothing
/// done) where the CPU lacks AVX2 or FMA.
#[doc(hidden)]
#[allow(clippy::too_many_arguments)]
pub fn gemm_former_avx2(
    m: usize,
    k: usize,
    n: usize,
    a: View<'_>,
    b: &[f32],
    ldb: usize,
    c: &mut [f32],
    ldc: usize,
    accumulate: bool,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if Kernel::Avx2Fma.supported() && m > 0 && n > 0 {
        assert!(a.fits(m, k), "gemm: A out of bounds");
        assert!(
            k == 0 || (ldb >= n && (k - 1) * ldb + n <= b.len()),
            "gemm: B out of bounds"
        );
        assert!(
            ldc >= n && (m - 1) * ldc + n <= c.len(),
            "gemm: C out of bounds"
        );
        // SAFETY: AVX2 and FMA were detected just above; the body is safe code.
        unsafe { tiled_avx2(m, k, n, a, b, ldb, c, ldc, accumulate) };
        return true;
    }
    let _ = (m, k, n, a, b, ldb, c, ldc, accumulate);
    false
}

/// [`gemm`] on a chosen kernel (for tests and benchmarks).
#[allow(clippy::too_many_arguments)]
pub fn gemm_with(
    kern: Kernel,
    m: usize,
    k: usize,
    n: usize,
    a: View<'_>,
    b: &[f32],
    ldb: usize,
    c: &mut [f32],
    ldc: usize,
    accumulate: bool,
) {
    if m == 0 || n == 0 {
        return;
    }
    assert!(a.fits(m, k), "gemm: A out of bounds");
    assert!(
        k == 0 || (ldb >= n && (k - 1) * ldb + n <= b.len()),
        "gemm: B out of bounds"
    );
    assert!(
        ldc >= n && (m - 1) * ldc + n <= c.len(),
        "gemm: C out of bounds"
    );
    // A kernel the CPU lacks falls back to the portable one.
    let kern = if supported(kern) {
        kern
    } else {
        Kernel::Portable
    };
    match kern {
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx512 => {
            // SAFETY: AVX-512F is present (checked just above); the asserts keep every index
            // the kernel touches inside the slices (A up to (m−1)·rs + (k−1)·cs, B up to
            // (k−1)·ldb + n − 1, C up to (m−1)·ldc + n − 1; tails use masked loads/stores).
            unsafe { avx512::gemm(m, k, n, a, b, ldb, c, ldc, accumulate) }
        }
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2Fma => {
            // SAFETY: AVX2 and FMA are present (checked just above); the asserts keep every
            // index the kernel touches inside the slices (as for AVX-512; the column tail
            // uses masked loads and stores).
            unsafe { avx2::gemm(m, k, n, a, b, ldb, c, ldc, accumulate) }
        }
        _ => tiled::gemm::<false>(m, k, n, a, b, ldb, c, ldc, accumulate),
    }
}

/// The portable tiles compiled for AVX2 + FMA: the AVX2 path before its hand-written tiles,
/// kept as the reference they must match bit for bit.
#[cfg(target_arch = "x86_64")]
#[allow(clippy::too_many_arguments)]
#[target_feature(enable = "avx2,fma")]
unsafe fn tiled_avx2(
    m: usize,
    k: usize,
    n: usize,
    a: View<'_>,
    b: &[f32],
    ldb: usize,
    c: &mut [f32],
    ldc: usize,
    accumulate: bool,
) {
    tiled::gemm::<true>(m, k, n, a, b, ldb, c, ldc, accumulate);
}

/// Register tiles in plain Rust (fixed-size arrays the compiler keeps in vector registers),
/// for any target; `FMA` uses fused multiply-adds, which only pays where the CPU has them.
mod tiled {
    use super::View;

    const MR: usize = 4;
    const NR: usize = 16;

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn gemm<const FMA: bool>(
        m: usize,
        k: usize,
        n: usize,
        a: View<'_>,
        b: &[f32],
        ldb: usize,
        c: &mut [f32],
        ldc: usize,
        accumulate: bool,
    ) {
        let full = n / NR * NR;
        let mut i0 = 0;
        while i0 < m {
            let mr = MR.min(m - i0);
            for j0 in (0..full).step_by(NR) {
                if mr == MR {
                    tile::<FMA, MR>(k, a, i0, j0, b, ldb, c, ldc, accumulate);
                } else {
                    for i in i0..i0 + mr {
                        tile::<FMA, 1>(k, a, i, j0, b, ldb, c, ldc, accumulate);
                    }
                }
            }
            for i in i0..i0 + mr {
                let crow = &mut c[i * ldc + full..i * ldc + n];
                if !accumulate {
                    crow.fill(0.0);
                }
                for l in 0..k {
                    let x = a.data[i * a.rs + l * a.cs];
                    let brow = &b[l * ldb + full..l * ldb + n];
                    for (cv, bv) in crow.iter_mut().zip(brow) {
                        *cv = madd::<FMA>(x, *bv, *cv);
                    }
                }
            }
            i0 += mr;
        }
    }

    #[inline(always)]
    fn madd<const FMA: bool>(x: f32, y: f32, acc: f32) -> f32 {
        if FMA { x.mul_add(y, acc) } else { acc + x * y }
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn tile<const FMA: bool, const R: usize>(
        k: usize,
        a: View<'_>,
        i0: usize,
        j0: usize,
        b: &[f32],
        ldb: usize,
        c: &mut [f32],
        ldc: usize,
        accumulate: bool,
    ) {
        let mut acc = [[0.0f32; NR]; R];
        for l in 0..k {
            let brow: &[f32; NR] = b[l * ldb + j0..l * ldb + j0 + NR]
                .try_into()
                .expect("a slice of NR elements");
            for (r, row) in acc.iter_mut().enumerate() {
                let x = a.data[(i0 + r) * a.rs + l * a.cs];
                for (v, bv) in row.iter_mut().zip(brow) {
                    *v = madd::<FMA>(x, *bv, *v);
                }
            }
        }
        for (r, row) in acc.iter().enumerate() {
            let crow = &mut c[(i0 + r) * ldc + j0..(i0 + r) * ldc + j0 + NR];
            for (cv, v) in crow.iter_mut().zip(row) {
                *cv = if accumulate { *cv + v } else { *v };
            }
        }
    }
}

/// AVX2 + FMA register tiles of 6 rows × 16 columns (12 of the 16 ymm registers accumulate,
/// two hold the row of B, one the broadcast element of A), walked column block by column
/// block so that a `k × 16` panel of B (16 KiB at k = 256) stays in L1 while A streams past.
///
/// Each element of C is the same chain of fused multiply-adds as in the portable tiles built
/// for FMA (`acc = fma(a_il, b_lj, acc)` for l = 0, 1, …, from 0, then `c + acc`; the columns
/// past the last full 16 chain from C itself), so the AVX2 path's results did not change
/// when these tiles replaced them (a test compares the bits).
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::View;
    use std::arch::x86_64::*;

    const MR: usize = 6;
    const NR: usize = 16;

    #[allow(clippy::too_many_arguments)]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn gemm(
        m: usize,
        k: usize,
        n: usize,
        a: View<'_>,
        b: &[f32],
        ldb: usize,
        c: &mut [f32],
        ldc: usize,
        accumulate: bool,
    ) {
        let (ap, bp, cp) = (a.data.as_ptr(), b.as_ptr(), c.as_mut_ptr());
        let full = n / NR * NR;
        // SAFETY: (for every pointer offset below) the caller's bounds checks cover every
        // (i, l, j) with i < m, l < k, j < n; tiles touch only such elements, and the tail
        // loads and stores only lanes j < n under a mask.
        unsafe {
            for j0 in (0..full).step_by(NR) {
                let mut i0 = 0;
                while i0 < m {
                    let mr = (m - i0).min(MR);
                    let args = (
                        k,
                        ap.add(i0 * a.rs),
                        a.rs,
                        a.cs,
                        bp.add(j0),
                        ldb,
                        cp.add(i0 * ldc + j0),
                        ldc,
                        accumulate,
                    );
                    match mr {
                        6 => tile::<6>(args),
                        5 => tile::<5>(args),
                        4 => tile::<4>(args),
                        3 => tile::<3>(args),
                        2 => tile::<2>(args),
                        _ => tile::<1>(args),
                    }
                    i0 += mr;
                }
            }
            if full < n {
                let w = n - full;
                let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
                let m0 = _mm256_cmpgt_epi32(_mm256_set1_epi32(w.min(8) as i32), lane);
                let m1 = _mm256_cmpgt_epi32(_mm256_set1_epi32(w.saturating_sub(8) as i32), lane);
                for i in 0..m {
                    let crow = cp.add(i * ldc + full);
                    let (mut c0, mut c1) = if accumulate {
                        (
                            _mm256_maskload_ps(crow, m0),
                            _mm256_maskload_ps(crow.add(8), m1),
                        )
                    } else {
                        (_mm256_setzero_ps(), _mm256_setzero_ps())
                    };
                    for l in 0..k {
                        let x = _mm256_broadcast_ss(&*ap.add(i * a.rs + l * a.cs));
                        let brow = bp.add(l * ldb + full);
                        c0 = _mm256_fmadd_ps(x, _mm256_maskload_ps(brow, m0), c0);
                        c1 = _mm256_fmadd_ps(x, _mm256_maskload_ps(brow.add(8), m1), c1);
                    }
                    _mm256_maskstore_ps(crow, m0, c0);
                    _mm256_maskstore_ps(crow.add(8), m1, c1);
                }
            }
        }
    }

    type TileArgs = (
        usize,
        *const f32,
        usize,
        usize,
        *const f32,
        usize,
        *mut f32,
        usize,
        bool,
    );

    /// One `R × 16` tile of C over all `k` steps.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn tile<const R: usize>(args: TileArgs) {
        let (k, a, rsa, csa, b, ldb, c, ldc, accumulate) = args;
        let mut acc = [[_mm256_setzero_ps(); 2]; R];
        // SAFETY: in bounds by the caller's contract (rows < R, l < k, 16 columns of B and C).
        unsafe {
            for l in 0..k {
                let brow = b.add(l * ldb);
                let b0 = _mm256_loadu_ps(brow);
                let b1 = _mm256_loadu_ps(brow.add(8));
                let al = a.add(l * csa);
                for (r, row) in acc.iter_mut().enumerate() {
                    let x = _mm256_broadcast_ss(&*al.add(r * rsa));
                    row[0] = _mm256_fmadd_ps(x, b0, row[0]);
                    row[1] = _mm256_fmadd_ps(x, b1, row[1]);
                }
            }
            for (r, row) in acc.iter().enumerate() {
                let p = c.add(r * ldc);
                let (o0, o1) = if accumulate {
                    (
                        _mm256_add_ps(_mm256_loadu_ps(p), row[0]),
                        _mm256_add_ps(_mm256_loadu_ps(p.add(8)), row[1]),
                    )
                } else {
                    (row[0], row[1])
                };
                _mm256_storeu_ps(p, o0);
                _mm256_storeu_ps(p.add(8), o1);
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::View;
    use std::arch::x86_64::*;

    /// Rows of C per register tile; with four 16-lane vectors per row that is 16 accumulators.
    const MR: usize = 4;
    /// Depth of one pass over B, so that a 64-wide block of B (32 KiB) stays in L1.
    const KC: usize = 128;

    #[allow(clippy::too_many_arguments)]
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn gemm(
        m: usize,
        k: usize,
        n: usize,
        a: View<'_>,
        b: &[f32],
        ldb: usize,
        c: &mut [f32],
        ldc: usize,
        accumulate: bool,
    ) {
        let (ap, bp, cp) = (a.data.as_ptr(), b.as_ptr(), c.as_mut_ptr());
        if k == 0 && !accumulate {
            for i in 0..m {
                c[i * ldc..i * ldc + n].fill(0.0);
            }
            return;
        }
        let mut k0 = 0;
        while k0 < k.max(1) {
            let kc = KC.min(k - k0);
            let acc = accumulate || k0 > 0;
            let mut j0 = 0;
            while j0 < n {
                let w = (n - j0).min(64);
                let nv = w.div_ceil(16);
                let tail = w - 16 * (nv - 1);
                let mask: __mmask16 = if tail == 16 {
                    0xffff
                } else {
                    (1u16 << tail) - 1
                };
                let mut i0 = 0;
                while i0 < m {
                    let mr = (m - i0).min(MR);
                    // SAFETY: (for the pointer offsets) the caller's bounds checks cover every
                    // (i0 + r, k0 + l, j0 + lane) with r < mr, l < kc, lane < w.
                    unsafe {
                        let a0 = ap.add(i0 * a.rs + k0 * a.cs);
                        let b0 = bp.add(k0 * ldb + j0);
                        let c0 = cp.add(i0 * ldc + j0);
                        let args = (kc, a0, a.rs, a.cs, b0, ldb, c0, ldc, mask, acc);
                        match (mr, nv) {
                            (4, 4) => tile::<4, 4>(args),
                            (4, 3) => tile::<4, 3>(args),
                            (4, 2) => tile::<4, 2>(args),
                            (4, 1) => tile::<4, 1>(args),
                            (3, 4) => tile::<3, 4>(args),
                            (3, 3) => tile::<3, 3>(args),
                            (3, 2) => tile::<3, 2>(args),
                            (3, 1) => tile::<3, 1>(args),
                            (2, 4) => tile::<2, 4>(args),
                            (2, 3) => tile::<2, 3>(args),
                            (2, 2) => tile::<2, 2>(args),
                            (2, 1) => tile::<2, 1>(args),
                            (1, 4) => tile::<1, 4>(args),
                            (1, 3) => tile::<1, 3>(args),
                            (1, 2) => tile::<1, 2>(args),
                            _ => tile::<1, 1>(args),
                        }
                    }
                    i0 += mr;
                }
                j0 += w;
            }
            k0 += KC;
            if k == 0 {
                break;
            }
        }
    }

    type TileArgs = (
        usize,
        *const f32,
        usize,
        usize,
        *const f32,
        usize,
        *mut f32,
        usize,
        __mmask16,
        bool,
    );

    /// One `R × 16·V` tile of C over `kc` steps; the last vector of each row is masked.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn tile<const R: usize, const V: usize>(args: TileArgs) {
        let (kc, a, rsa, csa, b, ldb, c, ldc, mask, accumulate) = args;
        let mut acc = [[_mm512_setzero_ps(); V]; R];
        // SAFETY: in-bounds by the caller's contract; the last vector is loaded and stored
        // under `mask`, so lanes past the matrix are never touched.
        unsafe {
            for l in 0..kc {
                let brow = b.add(l * ldb);
                let mut bv = [_mm512_setzero_ps(); V];
                for (v, x) in bv.iter_mut().enumerate() {
                    *x = if v + 1 == V {
                        _mm512_maskz_loadu_ps(mask, brow.add(16 * v))
                    } else {
                        _mm512_loadu_ps(brow.add(16 * v))
                    };
                }
                for (r, row) in acc.iter_mut().enumerate() {
                    let av = _mm512_set1_ps(*a.add(r * rsa + l * csa));
                    for (x, y) in row.iter_mut().zip(&bv) {
                        *x = _mm512_fmadd_ps(av, *y, *x);
                    }
                }
            }
            for (r, row) in acc.iter().enumerate() {
                let crow = c.add(r * ldc);
                for (v, x) in row.iter().enumerate() {
                    let p = crow.add(16 * v);
                    let m = if v + 1 == V { mask } else { 0xffff };
                    let out = if accumulate {
                        _mm512_add_ps(*x, _mm512_maskz_loadu_ps(m, p))
                    } else {
                        *x
                    };
                    _mm512_mask_storeu_ps(p, m, out);
                }
            }
        }
    }
}

/// `dst[c·ld + r] = src[r·cols + c]`: the transpose of a `rows × cols` row-major `src`, with
/// row stride `ld ≥ rows`.
pub fn transpose(src: &[f32], rows: usize, cols: usize, dst: &mut [f32], ld: usize) {
    assert!(ld >= rows && src.len() >= rows * cols);
    assert!(cols == 0 || dst.len() >= (cols - 1) * ld + rows);
    const BLOCK: usize = 16;
    for r0 in (0..rows).step_by(BLOCK) {
        for c0 in (0..cols).step_by(BLOCK) {
            for r in r0..(r0 + BLOCK).min(rows) {
                for c in c0..(c0 + BLOCK).min(cols) {
                    dst[c * ld + r] = src[r * cols + c];
                }
            }
        }
    }
}

/// A row stride for a matrix `width` floats wide that is not a multiple of 1 KiB, so that
/// walking down a column of it does not map every row onto the same few L1 cache sets (with
/// H = 256 a plain stride made the weight-gradient product a third slower).
pub fn padded(width: usize) -> usize {
    if width >= 64 && width.is_power_of_two() {
        width + 16
    } else {
        width
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(m: usize, k: usize, n: usize, a: View, b: &[f32], ldb: usize) -> Vec<f64> {
        let mut c = vec![0.0; m * n];
        for i in 0..m {
            for j in 0..n {
                c[i * n + j] = (0..k)
                    .map(|l| f64::from(a.data[i * a.rs + l * a.cs]) * f64::from(b[l * ldb + j]))
                    .sum();
            }
        }
        c
    }

    #[test]
    fn kernels_match_a_naive_product_on_awkward_shapes() {
        let kernels = [Kernel::Avx512, Kernel::Avx2Fma, Kernel::Portable];
        for (m, k, n) in [
            (1, 3, 1),
            (5, 7, 3),
            (4, 300, 64),
            (9, 129, 70),
            (64, 256, 17),
            (2, 0, 5),
        ] {
            let at: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
            let ldb = n + 3;
            let b: Vec<f32> = (0..k * ldb).map(|i| (i as f32 * 0.91).cos()).collect();
            // A given as the transpose of a row-major k×m matrix
            let a = View::transposed(&at, m);
            let want = naive(m, k, n, a, &b, ldb);
            for kern in kernels {
                let ldc = n + 1;
                let mut c = vec![1.0f32; m * ldc];
                gemm_with(kern, m, k, n, a, &b, ldb, &mut c, ldc, true);
                for i in 0..m {
                    for j in 0..n {
                        let got = f64::from(c[i * ldc + j]) - 1.0;
                        assert!(
                            (got - want[i * n + j]).abs() < 1e-4,
                            "{kern:?} {m}×{k}×{n} at ({i},{j})"
                        );
                    }
                    assert_eq!(c[i * ldc + n], 1.0, "padding column untouched");
                }
                let mut c = vec![f32::NAN; m * ldc];
                gemm_with(kern, m, k, n, a, &b, ldb, &mut c, ldc, false);
                assert!((0..m).all(|i| {
                    (0..n).all(|j| (f64::from(c[i * ldc + j]) - want[i * n + j]).abs() < 1e-4)
                }));
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_tiles_have_the_bits_of_the_portable_fma_tiles() {
        if !Kernel::Avx2Fma.supported() {
            return;
        }
        for (m, k, n) in [
            (1, 3, 1),
            (7, 5, 3),
            (13, 300, 64),
            (6, 129, 70),
            (64, 256, 17),
            (256, 64, 256),
            (3, 0, 33),
        ] {
            let at: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
            let ldb = n + 5;
            let b: Vec<f32> = (0..k * ldb)
                .map(|i| (i as f32 * 0.91).cos() * 1e-3)
                .collect();
            for a in [View::transposed(&at, m), View::rows(&at, k)] {
                for accumulate in [false, true] {
                    let ldc = n + 2;
                    let init: Vec<f32> = (0..m * ldc).map(|i| (i as f32 * 0.13).tan()).collect();
                    let (mut want, mut got) = (init.clone(), init.clone());
                    // SAFETY: AVX2 and FMA present (checked above); shapes in bounds.
                    unsafe { tiled_avx2(m, k, n, a, &b, ldb, &mut want, ldc, accumulate) };
                    gemm_with(
                        Kernel::Avx2Fma,
                        m,
                        k,
                        n,
                        a,
                        &b,
                        ldb,
                        &mut got,
                        ldc,
                        accumulate,
                    );
                    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&got), bits(&want), "{m}×{k}×{n} acc {accumulate}");
                }
            }
        }
    }

    #[test]
    fn transpose_swaps_indices() {
        let src: Vec<f32> = (0..6 * 35).map(|i| i as f32).collect();
        let mut dst = vec![-1.0; 35 * 9];
        transpose(&src, 6, 35, &mut dst, 9);
        for r in 0..6 {
            for c in 0..35 {
                assert_eq!(dst[c * 9 + r], src[r * 35 + c]);
            }
        }
        assert_eq!(dst[7], -1.0, "padding untouched");
    }
}
