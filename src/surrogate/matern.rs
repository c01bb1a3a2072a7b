//! The GP's Matérn-5/2 kernel: the scalar function and its derivative (the MAP fit), and the
//! kernel row `k(x, X)` of a prediction against every data row.
//!
//! The row is half of a prediction (the other half is a triangular solve), and a GP's
//! surrogate search makes thousands of predictions per proposal. It is computed over the
//! data stored column by column, eight data rows at a time with their sums in the vector
//! lanes, instead of a loop over the few dimensions of one row with a branch per factor in
//! each; the exponentials are vectorized too ([`linalg::exp_neg`]). Every
//! entry still takes the same operations in the same order as the row-by-row formula
//! (`r² = Σ_l θ_l d_l²` with l ascending, then `m(r²)`, none of them fused), and the fit's K
//! takes the same exponentials, so a row at a data point is that point's column of K (less
//! the diagonal's noise) to the bit, on every build of [`crate::simd`] (tested: each build
//! against the formula written out one row at a time, and rows against the fit's K).

use super::linalg;
use crate::simd::Path;

/// `m(r²) = (1 + √5 r + 5/3 r²) e^{−√5 r}`, the Matérn-5/2 correlation at squared scaled
/// distance r², from r² and its `r = √(5 r²)` and `e^{−r}` (which callers compute in bulk).
#[inline(always)]
pub fn matern_with(r2: f64, r: f64, e: f64) -> f64 {
    (1.0 + r + 5.0 / 3.0 * r2) * e
}

/// d m / d(r²), from `r = √(5 r²)` and `e^{−r}`.
#[inline(always)]
pub fn matern_deriv_with(r: f64, e: f64) -> f64 {
    -5.0 / 6.0 * (1.0 + r) * e
}

/// The data a kernel row is computed against: `n` scaled rows stored by dimension
/// (`cols[l·n + i]` is row i's coordinate l), with the fitted weights θ_l and the
/// dimensions that are factors (compared by a Hamming term, 0 or 1).
#[derive(Debug, Clone)]
pub struct RowData<'a> {
    pub cols: &'a [f64],
    pub n: usize,
    pub theta: &'a [f64],
    pub factor: &'a [bool],
    pub scale: f64,
}

/// `out[i] = scale · m(r²(xt, row i))` for the scaled point `xt`; `work` is scratch of
/// length ≥ 2n.
pub fn row(data: &RowData<'_>, xt: &[f64], out: &mut [f64], work: &mut [f64]) {
    match crate::simd::path() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU supports AVX-512F, AVX2 and FMA, checked at run time by `path`.
        Path::Avx512 => unsafe { row_avx512(data, xt, out, work) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU supports AVX2 and FMA, checked at run time by `path`.
        Path::Avx2Fma => unsafe { row_avx2(data, xt, out, work) },
        _ => row_kernel(data, xt, out, work),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn row_avx512(data: &RowData<'_>, xt: &[f64], out: &mut [f64], work: &mut [f64]) {
    row_kernel(data, xt, out, work);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn row_avx2(data: &RowData<'_>, xt: &[f64], out: &mut [f64], work: &mut [f64]) {
    row_kernel(data, xt, out, work);
}

/// The row, eight data rows at a time: their weighted squared distances accumulated over
/// the dimensions in registers (l ascending, as the formula), `r = √(5 r²)`, then the
/// exponentials ([`linalg::exp_neg`], vectorized, as the fit's K takes them) and the product.
/// A pass per dimension over the whole row, as this kernel first ran, loads and stores every
/// partial sum once per dimension; the blocks keep the sums in a register (an eighth of a
/// 10-D GP run's samples were in this kernel on a Zen 5 EPYC) and give the same bits.
#[inline(always)]
fn row_kernel(data: &RowData<'_>, xt: &[f64], out: &mut [f64], work: &mut [f64]) {
    const B: usize = 8;
    let n = data.n;
    let r2 = &mut out[..n];
    let (r, e) = work[..2 * n].split_at_mut(n);
    let is_factor = |l: usize| data.factor.get(l).copied().unwrap_or(false);
    let full = n - n % B;
    for i in (0..full).step_by(B) {
        let mut acc = [0.0f64; B];
        for (l, (&t, &x)) in data.theta.iter().zip(xt).enumerate() {
            let col = &data.cols[l * n + i..l * n + i + B];
            if is_factor(l) {
                for (a, &v) in acc.iter_mut().zip(col) {
                    *a += t * f64::from(x - v != 0.0);
                }
            } else {
                for (a, &v) in acc.iter_mut().zip(col) {
                    let d = x - v;
                    *a += t * (d * d);
                }
            }
        }
        r2[i..i + B].copy_from_slice(&acc);
        for (ri, &q) in r[i..i + B].iter_mut().zip(&acc) {
            *ri = (5.0 * q).sqrt();
        }
    }
    for i in full..n {
        let mut acc = 0.0;
        for (l, (&t, &x)) in data.theta.iter().zip(xt).enumerate() {
            let v = data.cols[l * n + i];
            acc += if is_factor(l) {
                t * f64::from(x - v != 0.0)
            } else {
                let d = x - v;
                t * (d * d)
            };
        }
        r2[i] = acc;
        r[i] = (5.0 * acc).sqrt();
    }
    e.copy_from_slice(r);
    linalg::exp_neg(e);
    let s = data.scale;
    for ((q, &ri), &ei) in r2.iter_mut().zip(r.iter()).zip(e.iter()) {
        *q = s * matern_with(*q, ri, ei);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Path;

    /// A small xorshift stream, so the test needs no RNG crate state.
    fn stream(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The row by rows, as the formula reads: the reference every build must match.
    fn row_by_rows(d: &RowData<'_>, xt: &[f64]) -> Vec<f64> {
        (0..d.n)
            .map(|i| {
                let mut r2 = 0.0;
                for (l, &t) in d.theta.iter().enumerate() {
                    let diff = xt[l] - d.cols[l * d.n + i];
                    r2 += t * if d.factor[l] {
                        f64::from(diff != 0.0)
                    } else {
                        diff * diff
                    };
                }
                d.scale * matern(r2)
            })
            .collect()
    }

    #[test]
    fn every_build_has_the_bits_of_the_row_by_row_formula() {
        let mut u = stream(7);
        for &(n, k) in &[(1, 1), (7, 3), (33, 6), (120, 10)] {
            // Factors take codes 0..3 so that equal and unequal codes both occur.
            let factor: Vec<bool> = (0..k).map(|l| l % 3 == 2).collect();
            let mut cols = vec![0.0; n * k];
            for l in 0..k {
                for i in 0..n {
                    cols[l * n + i] = if factor[l] { (u() * 3.0).floor() } else { u() };
                }
            }
            let theta: Vec<f64> = (0..k).map(|_| 0.05 + 20.0 * u()).collect();
            let xt: Vec<f64> = (0..k).map(|l| if factor[l] { 1.0 } else { u() }).collect();
            let d = RowData {
                cols: &cols,
                n,
                theta: &theta,
                factor: &factor,
                scale: 1.7,
            };
            let want = row_by_rows(&d, &xt);
            let mut got = vec![0.0; n];
            let mut work = vec![0.0; 2 * n];
            row_kernel(&d, &xt, &mut got, &mut work);
            assert_eq!(got, want, "portable n={n} k={k}");
            #[cfg(target_arch = "x86_64")]
            {
                if Path::Avx2Fma.supported() {
                    got.fill(0.0);
                    // SAFETY: AVX2 and FMA checked just above.
                    unsafe { row_avx2(&d, &xt, &mut got, &mut work) };
                    assert_eq!(got, want, "avx2 n={n} k={k}");
                }
                if Path::Avx512.supported() {
                    got.fill(0.0);
                    // SAFETY: AVX-512F checked just above.
                    unsafe { row_avx512(&d, &xt, &mut got, &mut work) };
                    assert_eq!(got, want, "avx512 n={n} k={k}");
                }
            }
        }
    }

    /// m and dm/dr² at one r², through the same exponential as the rows.
    fn matern(r2: f64) -> f64 {
        let r = (5.0 * r2).sqrt();
        let mut e = [r];
        linalg::exp_neg(&mut e);
        matern_with(r2, r, e[0])
    }

    fn matern_deriv(r2: f64) -> f64 {
        let r = (5.0 * r2).sqrt();
        let mut e = [r];
        linalg::exp_neg(&mut e);
        matern_deriv_with(r, e[0])
    }

    /// The Matérn-5/2 shape: 1 at distance 0, decreasing, and the derivative is the slope.
    #[test]
    fn matern_shape() {
        assert_eq!(matern(0.0), 1.0);
        let mut last = 1.0;
        for i in 1..50 {
            let r2 = i as f64 * 0.1;
            let v = matern(r2);
            assert!(v < last && v > 0.0);
            last = v;
            let h = 1e-6;
            let fd = (matern(r2 + h) - matern(r2 - h)) / (2.0 * h);
            assert!((fd - matern_deriv(r2)).abs() < 1e-7);
        }
    }
}
