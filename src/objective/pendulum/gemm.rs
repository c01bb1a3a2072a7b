//! The one matrix product the agent needs, `C ← A·B (+ C)`, on strided f32 slices.
//!
//! Backed by the `matrixmultiply` crate: it packs both operands, so transposes cost nothing
//! beyond a stride, and it picks its AVX-512 / AVX2+FMA micro-kernel by runtime feature
//! detection, so the binary still runs on machines without them. Chosen by measurement
//! (`cargo bench --bench ddpg -- gemm`); see the bench for the figures.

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

/// `C[m×n] ← A[m×k]·B[k×n]`, or `C ← C + A·B` with `accumulate`; C is row-major with row
/// stride `c_rs` (≥ n), so a product can write into a column block of a wider matrix.
#[allow(clippy::too_many_arguments)]
pub fn gemm(
    m: usize,
    k: usize,
    n: usize,
    a: View<'_>,
    b: View<'_>,
    c: &mut [f32],
    c_rs: usize,
    accumulate: bool,
) {
    assert!(a.fits(m, k) && b.fits(k, n), "gemm operand out of bounds");
    assert!(
        m == 0 || n == 0 || (c_rs >= n && (m - 1) * c_rs + n <= c.len()),
        "gemm output out of bounds"
    );
    if m == 0 || n == 0 {
        return;
    }
    let beta = if accumulate { 1.0 } else { 0.0 };
    // SAFETY: the asserts above keep every index the product touches inside the three slices
    // (the largest reached index is (rows−1)·rs + (cols−1)·cs); `c` is borrowed mutably, so it
    // cannot alias `a` or `b`.
    unsafe {
        matrixmultiply::sgemm(
            m,
            k,
            n,
            1.0,
            a.data.as_ptr(),
            a.rs as isize,
            a.cs as isize,
            b.data.as_ptr(),
            b.rs as isize,
            b.cs as isize,
            beta,
            c.as_mut_ptr(),
            c_rs as isize,
            1,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(m: usize, k: usize, n: usize, a: View, b: View) -> Vec<f32> {
        let mut c = vec![0.0; m * n];
        for i in 0..m {
            for j in 0..n {
                c[i * n + j] = (0..k)
                    .map(|l| a.data[i * a.rs + l * a.cs] * b.data[l * b.rs + j * b.cs])
                    .sum();
            }
        }
        c
    }

    #[test]
    fn matches_naive_product_with_transposes_and_accumulation() {
        let (m, k, n) = (5, 7, 3);
        let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
        let bt: Vec<f32> = (0..n * k).map(|i| (i as f32 * 0.91).cos()).collect();
        // B given as the transpose of a row-major n×k matrix
        let want = naive(m, k, n, View::rows(&a, k), View::transposed(&bt, k));
        let mut c = vec![1.0; m * 4];
        gemm(
            m,
            k,
            n,
            View::rows(&a, k),
            View::transposed(&bt, k),
            &mut c,
            4,
            true,
        );
        for i in 0..m {
            for j in 0..n {
                assert!((c[i * 4 + j] - 1.0 - want[i * n + j]).abs() < 1e-5);
            }
            assert_eq!(c[i * 4 + 3], 1.0, "column outside the block untouched");
        }
    }
}
