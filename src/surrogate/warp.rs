//! Output warping: the surrogate is fitted to a monotone transform of y
//! (`model.compress_tail`).
//!
//! Why: a Kriging model fitted to raw values where a few evaluations are orders of magnitude
//! worse than the rest (BBOB's bent cigar in 5-D spans 1e7 to 1e10 over its initial design,
//! and a diverged training run in hyperparameter tuning does the same) estimates a process
//! variance set by those few values. The predicted uncertainty far from the data then dwarfs
//! every improvement near the best point, expected improvement is largest at the corners of
//! the box, and the search goes there run after run: on that function spotlang's default
//! made no progress after its design on 3 of 3 instances. Compressing the upper tail keeps
//! the values near the best on their own scale (the search's end game is unchanged) and takes
//! the outliers' weight out of the variance.

/// `y` with every value above the median `m` replaced by `m + s · ln(1 + (y − m)/s)`, where
/// `s = m − min(y)`: the identity up to the median, continuous with slope 1 there, and
/// logarithmic beyond. Monotone, so the best point and the order of all points are kept.
/// Unchanged when fewer than three values are given or the lower half has no spread.
pub fn compress_tail(y: &[f64]) -> Vec<f64> {
    let n = y.len();
    if n < 3 {
        return y.to_vec();
    }
    let mut sorted = y.to_vec();
    sorted.sort_by(f64::total_cmp);
    let (min, m) = (sorted[0], sorted[n / 2]);
    let s = m - min;
    if !(s > 0.0 && s.is_finite()) {
        return y.to_vec();
    }
    y.iter()
        .map(|&v| {
            if v <= m {
                v
            } else {
                m + s * ((v - m) / s).ln_1p()
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_up_to_the_median_log_beyond() {
        let y = [4.0, 1.0, 3.0, 1e6, 2.0];
        // sorted 1, 2, 3, 4, 1e6: median 3, s = 2
        let z = compress_tail(&y);
        assert_eq!(z[1], 1.0);
        assert_eq!(z[2], 3.0);
        assert_eq!(z[4], 2.0);
        assert_eq!(z[0], 3.0 + 2.0 * 0.5f64.ln_1p());
        assert_eq!(z[3], 3.0 + 2.0 * ((1e6 - 3.0) / 2.0f64).ln_1p());
        assert!(z[3] < 30.0);
    }

    #[test]
    fn order_is_kept() {
        let y: Vec<f64> = (0..40)
            .map(|i| ((i * 7919) % 97) as f64 * 10f64.powi(i % 6))
            .collect();
        let z = compress_tail(&y);
        for i in 0..y.len() {
            for j in 0..y.len() {
                assert_eq!(y[i] < y[j], z[i] < z[j], "{i} {j}");
            }
        }
    }

    #[test]
    fn degenerate_inputs_are_left_alone() {
        assert_eq!(compress_tail(&[5.0, 1.0]), vec![5.0, 1.0]);
        assert_eq!(
            compress_tail(&[2.0, 2.0, 2.0, 9.0]),
            vec![2.0, 2.0, 2.0, 9.0]
        );
        assert!(compress_tail(&[]).is_empty());
    }
}
