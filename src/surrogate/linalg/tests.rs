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
                assert!((l[i + j * n] - lref[(i, j)]).abs() < 1e-12 * (1.0 + lref[(i, j)].abs()));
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
        unsafe { avx512::exp_neg512(&mut v) };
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
        if Level::Avx2Fma.supported() {
            // SAFETY: AVX2 and FMA were detected.
            assert!(unsafe { avx2::cholesky(&mut l4, n) });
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

/// A Kriging correlation matrix as the likelihood builds it: `exp(−Σ θ d²)` on `n` points of
/// a scrambled grid in `k` dimensions, plus the nugget `lambda` on the diagonal.
fn kriging_psi(n: usize, k: usize, theta: f64, lambda: f64, seed: u64) -> Vec<f64> {
    let coord = |i: usize, l: usize| {
        let h = (i as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (l as u64 + seed) << 32;
        (h.wrapping_mul(0xbf58_476d_1ce4_e5b9) >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            let d: f64 = (0..k).map(|l| (coord(i, l) - coord(j, l)).powi(2)).sum();
            a[i + j * n] = (-theta * d).exp() + if i == j { lambda } else { 0.0 };
        }
    }
    a
}

/// The lower triangles of two factors have the same bits.
fn assert_same_bits(got: &[f64], want: &[f64], n: usize, what: &str) {
    for jj in 0..n {
        for ii in jj..n {
            assert_eq!(
                got[ii + jj * n].to_bits(),
                want[ii + jj * n].to_bits(),
                "{what}: n = {n}, L[{ii}][{jj}]"
            );
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[test]
fn the_avx2_tile_has_the_bits_of_the_portable_tiles_built_for_fma() {
    if !Level::Avx2Fma.supported() {
        return;
    }
    let sizes = (1usize..=40).chain([41, 47, 48, 49, 63, 64, 97, 150, 151, 299, 300, 301]);
    for n in sizes {
        for (which, a) in [
            ("grid", spd(n)),
            ("kriging", kriging_psi(n, 6, 3.0, 1e-6, n as u64)),
        ] {
            let (mut packed, mut unpacked, mut want) = (a.clone(), a.clone(), a.clone());
            // SAFETY: AVX2 and FMA were detected.
            let (ok1, ok2, ok3) = unsafe {
                (
                    avx2::cholesky(&mut packed, n),
                    avx2::cholesky_unpacked(&mut unpacked, n),
                    avx2::cholesky_portable_tiles(&mut want, n),
                )
            };
            assert!(ok1 && ok2 && ok3, "{which}, n = {n}");
            assert_same_bits(&packed, &want, n, which);
            assert_same_bits(&unpacked, &want, n, which);
        }
    }
}

/// The packed factorization's per-thread buffer keeps the previous call's panels (another
/// n, a failed factorization's NaN): none of it may reach a later factor.
#[cfg(target_arch = "x86_64")]
#[test]
fn the_avx2_packed_buffer_carries_nothing_between_calls() {
    if !Level::Avx2Fma.supported() {
        return;
    }
    // NaN in rows 200.. (below the diagonal and on it): the tiles of every group before 200
    // write NaN into those rows' panels, the pivot at 200 fails.
    let mut poisoned = kriging_psi(301, 6, 3.0, 1e-6, 1);
    for j in 0..301 {
        for i in j.max(200)..301 {
            poisoned[i + j * 301] = f64::NAN;
        }
    }
    for n in [301usize, 13, 150, 7, 298, 299, 301, 57] {
        // A factorization that fails part-way with NaN in its panels, then a good one.
        let mut bad = poisoned.clone();
        // SAFETY: AVX2 and FMA were detected.
        assert!(!unsafe { avx2::cholesky(&mut bad, 301) });
        let a = kriging_psi(n, 6, 2.0, 1e-6, 7);
        let (mut got, mut want) = (a.clone(), a.clone());
        // SAFETY: as above.
        let (ok1, ok2) = unsafe {
            (
                avx2::cholesky(&mut got, n),
                avx2::cholesky_portable_tiles(&mut want, n),
            )
        };
        assert!(ok1 && ok2, "n = {n}");
        assert_same_bits(&got, &want, n, "after a failed factorization");
    }
}

#[cfg(target_arch = "x86_64")]
#[test]
fn the_avx2_blocked_forward_sweeps_have_the_bits_of_the_fma_kernel() {
    if !Level::Avx2Fma.supported() {
        return;
    }
    for n in (0usize..=20).chain([31, 32, 33, 150, 299, 301]) {
        let mut l = kriging_psi(n, 6, 3.0, 1e-6, 3);
        // SAFETY: AVX2 and FMA were detected (so on every call below).
        assert!(unsafe { avx2::cholesky(&mut l, n) });
        let b1: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() + 1.0).collect();
        let b2: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos() - 0.5).collect();
        let (mut g1, mut w1) = (b1.clone(), b1.clone());
        // SAFETY: as above.
        unsafe {
            avx2::forward(&l, n, &mut g1);
            avx2::forward_reference(&l, n, &mut w1);
        }
        let (mut g2, mut g3, mut w2, mut w3) = (b1.clone(), b2.clone(), b1.clone(), b2.clone());
        // SAFETY: as above.
        unsafe {
            avx2::forward2(&l, n, &mut g2, &mut g3);
            avx2::forward2_reference(&l, n, &mut w2, &mut w3);
        }
        for (got, want) in [(&g1, &w1), (&g2, &w2), (&g3, &w3), (&g2, &w1)] {
            for (i, (x, y)) in got.iter().zip(want.iter()).enumerate() {
                assert_eq!(x.to_bits(), y.to_bits(), "n = {n}, entry {i}");
            }
        }
    }
}

/// The AVX2 inverse's blocked columns of L⁻¹ and its vectorized reductions have, entry for
/// entry, the bits of the sweeps and dot products they replaced, for sizes around their
/// blocks of four and eight columns and rows; and the same blocks by the diagonal's
/// reciprocals (the AVX-512 path's) the bits of the portable kernel compiled for FMA.
#[cfg(target_arch = "x86_64")]
#[test]
fn the_avx2_inverse_has_the_bits_of_the_sweeps_and_dot_products() {
    if !Level::Avx2Fma.supported() {
        return;
    }
    for n in (0usize..=20).chain([31, 32, 33, 63, 120, 150, 251]) {
        let mut l = kriging_psi(n, 6, 3.0, 1e-6, 5);
        // SAFETY: AVX2 and FMA were detected (so on every call below).
        assert!(unsafe { avx2::cholesky(&mut l, n) });
        let (mut z, mut zr) = (vec![f64::NAN; n * n], vec![f64::NAN; n * n]);
        // SAFETY: as above.
        unsafe {
            avx2::factor_inverse(&l, n, &mut z);
            avx2::factor_inverse_reference(&l, n, &mut zr);
        }
        for (e, (a, b)) in z.iter().zip(&zr).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "n = {n}, Z entry {e}");
        }
        let (mut inv, mut invr) = (vec![f64::NAN; n * n], vec![f64::NAN; n * n]);
        // SAFETY: as above.
        unsafe {
            avx2::inverse_from_factor_inverse(n, &mut inv, &z);
            avx2::inverse_from_factor_inverse_reference(n, &mut invr, &z);
        }
        for (e, (a, b)) in inv.iter().zip(&invr).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "n = {n}, K⁻¹ entry {e}");
        }
        // The dispatched inverse has the bits of its path's reference: on the AVX2 path the
        // former AVX2 build, on the AVX-512 path the portable FMA kernel (it multiplies by
        // the diagonal's reciprocals where the AVX2 sweep divides), on the portable path
        // (`SPOTLANG_KERNEL=portable`) the portable kernel itself.
        let (mut got, mut want) = (vec![f64::NAN; n * n], vec![f64::NAN; n * n]);
        let mut work = vec![0.0; n * n];
        chol_inverse(&l, n, &mut got, &mut work);
        match level() {
            Level::Avx512 => chol_inverse_kernel::<true>(&l, n, &mut want, &mut work),
            Level::Avx2Fma => {
                assert!(chol_inverse_former_avx2(&l, n, &mut want, &mut work).is_some());
            }
            Level::Portable => chol_inverse_kernel::<false>(&l, n, &mut want, &mut work),
        }
        for (e, (a, b)) in got.iter().zip(&want).enumerate() {
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "n = {n}, chol_inverse entry {e} ({} path)",
                level().name()
            );
        }
        // The AVX-512 path's: the blocks by reciprocals have the portable FMA kernel's bits.
        let (mut zr, mut zk) = (vec![f64::NAN; n * n], vec![f64::NAN; n * n]);
        // SAFETY: as above.
        unsafe { avx2::factor_inverse_by_reciprocals(&l, n, &mut zr) };
        factor_inverse_kernel::<true>(&l, n, &mut zk);
        for (e, (a, b)) in zr.iter().zip(&zk).enumerate() {
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "n = {n}, Z by reciprocals entry {e}"
            );
        }
        let (mut ir, mut ik) = (vec![f64::NAN; n * n], vec![f64::NAN; n * n]);
        let mut work2 = vec![0.0; n * n];
        // SAFETY: as above.
        unsafe { avx2::chol_inverse_by_reciprocals(&l, n, &mut ir, &mut work) };
        chol_inverse_kernel::<true>(&l, n, &mut ik, &mut work2);
        for (e, (a, b)) in ir.iter().zip(&ik).enumerate() {
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "n = {n}, K⁻¹ by reciprocals entry {e}"
            );
        }
    }
}

/// `weighted_row_sums` has, on this machine's path, the bits of the scalar loop for every
/// row, for widths and weight counts around its blocks of four columns and row counts around
/// its groups of four rows.
#[test]
fn weighted_row_sums_are_the_scalar_loop() {
    for width in 0usize..=13 {
        for k in (0..=width).filter(|k| *k == width || k % 3 == 0) {
            for rows in 0usize..=9 {
                let m: Vec<f64> = (0..rows * width + ROW_SUMS_SLACK)
                    .map(|i| ((i as f64) * 0.731).sin().abs() * 3.0)
                    .collect();
                let w: Vec<f64> = (0..k)
                    .map(|l| 0.1 + (l as f64 * 1.37).cos().abs())
                    .collect();
                let mut got = vec![f64::NAN; rows];
                weighted_row_sums(&m, width, &w, &mut got);
                for (p, g) in got.iter().enumerate() {
                    let mut q = 0.0;
                    for l in 0..k {
                        q += w[l] * m[p * width + l];
                    }
                    assert_eq!(g.to_bits(), q.to_bits(), "width {width}, k {k}, row {p}");
                }
            }
        }
    }
}

/// `row_dots` gives every row's `dot`, bit for bit, for sizes around its blocks
/// of four rows and chunks of eight columns.
#[test]
fn row_dots_are_linalg_dots() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    for n in [1, 3, 4, 5, 7, 8, 9, 16, 17, 31, 40, 63] {
        let m: Vec<f64> = (0..n * n).map(|_| rng.random::<f64>() - 0.5).collect();
        let v: Vec<f64> = (0..n).map(|_| rng.random::<f64>()).collect();
        let mut out = vec![f64::NAN; n];
        row_dots(&m, n, &v, &mut out);
        for i in 0..n {
            let want = dot(&m[i * n..i * n + n], &v);
            assert_eq!(out[i].to_bits(), want.to_bits(), "n = {n}, row {i}");
        }
    }
}

/// `chol_inverse` is the inverse: A · A⁻¹ = I to rounding, on the path this machine takes
/// and on the portable one, for sizes around the kernels' chunks of eight; the strict upper
/// triangle is left alone.
#[test]
fn chol_inverse_inverts() {
    for n in [1usize, 2, 7, 8, 9, 33, 120] {
        let a = spd(n);
        let mut l = a.clone();
        assert!(cholesky(&mut l, n));
        for portable in [false, true] {
            let mut inv = vec![f64::NAN; n * n];
            let mut work = vec![0.0; n * n];
            if portable {
                chol_inverse_kernel::<false>(&l, n, &mut inv, &mut work);
            } else {
                chol_inverse(&l, n, &mut inv, &mut work);
            }
            for j in 0..n {
                for i in 0..j {
                    assert!(inv[i + j * n].is_nan(), "upper ({i}, {j}) written");
                }
            }
            let sym = |i: usize, j: usize| inv[i.max(j) + i.min(j) * n];
            for i in 0..n {
                for j in 0..n {
                    let v: f64 = (0..n).map(|m| a[i.max(m) + i.min(m) * n] * sym(m, j)).sum();
                    let want = f64::from(i == j);
                    assert!((v - want).abs() < 1e-9, "n = {n}, ({i}, {j}): {v}");
                }
            }
        }
    }
}

/// `factor_inverse` is L⁻¹: L·Z = I to rounding, with exact zeros above the diagonal, on this
/// machine's path and on the portable one.
#[test]
fn factor_inverse_inverts_the_factor() {
    for n in [1usize, 2, 5, 8, 33, 120] {
        let mut l = spd(n);
        assert!(cholesky(&mut l, n));
        for portable in [false, true] {
            let mut z = vec![f64::NAN; n * n];
            if portable {
                factor_inverse_kernel::<false>(&l, n, &mut z);
            } else {
                factor_inverse(&l, n, &mut z);
            }
            for j in 0..n {
                for i in 0..n {
                    if i < j {
                        assert_eq!(z[i + j * n], 0.0, "n = {n}, above ({i}, {j})");
                        continue;
                    }
                    let v: f64 = (j..=i).map(|m| l[i + m * n] * z[m + j * n]).sum();
                    let want = f64::from(i == j);
                    assert!((v - want).abs() < 1e-9, "n = {n}, ({i}, {j}): {v}");
                }
            }
        }
    }
}

/// `lower_mul` has, for every vector of a block of 1, 2, 3, 4 or 8, the bits of the product
/// written out entry by entry (the chain of multiply-adds over j in order, fused as the
/// build fuses), for sizes around its blocks of rows; and the product with Z = L⁻¹ is the
/// forward solve against L to rounding.
#[test]
fn lower_mul_is_the_product_entry_by_entry() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let fma = fast_kernels();
    for n in [1usize, 3, 4, 5, 15, 16, 17, 31, 32, 33, 64, 100, 129] {
        let mut l = spd(n);
        assert!(cholesky(&mut l, n));
        let mut z = vec![0.0; n * n];
        factor_inverse(&l, n, &mut z);
        let stride = n.div_ceil(LOWER_MUL_ROWS) * LOWER_MUL_ROWS;
        let mut zp = vec![f64::NAN; stride * n];
        for (dst, src) in zp.chunks_mut(stride).zip(z.chunks(n)) {
            dst[..n].copy_from_slice(src);
            // The padding rows hold zeros in a GP's layout; NaN here shows they never reach
            // the output.
        }
        // The GP's layout: the same Z, zeros in the padding.
        let (padded, st) = padded_factor_inverse(&l, n);
        assert_eq!(st, stride);
        for j in 0..n {
            assert_eq!(padded[j * stride..j * stride + n], z[j * n..j * n + n]);
            assert!(
                padded[j * stride + n..(j + 1) * stride]
                    .iter()
                    .all(|v| *v == 0.0)
            );
        }
        let ks: Vec<Vec<f64>> = (0..8)
            .map(|_| (0..n).map(|_| rng.random::<f64>() - 0.3).collect())
            .collect();
        let want: Vec<Vec<f64>> = ks
            .iter()
            .map(|k| {
                (0..n)
                    .map(|i| {
                        (0..=i).fold(0.0, |acc, j| {
                            let (a, b) = (z[i + j * n], k[j]);
                            if fma { a.mul_add(b, acc) } else { a * b + acc }
                        })
                    })
                    .collect()
            })
            .collect();
        let check = |got: &[Vec<f64>], what: &str| {
            for (r, (g, w)) in got.iter().zip(&want).enumerate() {
                for i in 0..n {
                    assert_eq!(g[i], w[i], "{what}, n = {n}, vector {r}, entry {i}");
                }
            }
        };
        let mut out = vec![vec![f64::NAN; n]; 8];
        macro_rules! block {
            ($r:literal) => {{
                let k: [&[f64]; $r] = std::array::from_fn(|r| &ks[r][..]);
                let mut it = out.iter_mut();
                let o: [&mut [f64]; $r] =
                    std::array::from_fn(|_| it.next().map(|v| &mut v[..]).unwrap_or_default());
                lower_mul(&zp, stride, n, k, o);
                check(&out[..$r], concat!("block of ", $r));
            }};
        }
        block!(1);
        block!(2);
        block!(3);
        block!(4);
        block!(8);
        for (k, w) in ks.iter().zip(&want) {
            let mut v = k.clone();
            forward(&l, n, &mut v);
            for i in 0..n {
                assert!((v[i] - w[i]).abs() <= 1e-9 * (1.0 + v[i].abs()), "n = {n}");
            }
        }
    }
}
