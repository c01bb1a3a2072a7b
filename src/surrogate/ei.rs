//! Expected improvement and the value SPOT's infill search minimizes (reference §4.6).

/// R's `.Machine$double.xmin`, added inside the logarithm so EI = 0 gives a finite value.
pub const DOUBLE_XMIN: f64 = 2.225e-308;

/// Standard normal cumulative distribution function.
#[inline]
pub fn norm_cdf(z: f64) -> f64 {
    0.5 * statrs::function::erf::erfc(-z / std::f64::consts::SQRT_2)
}

/// Standard normal density.
#[inline]
pub fn norm_pdf(z: f64) -> f64 {
    (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// Expected improvement of a normal prediction (mean, sd) below `min`:
/// `(m − ŷ)·Φ((m − ŷ)/s) + s·φ((m − ŷ)/s)`, SPOT's formula.
///
/// Guards (deviations where SPOT would produce NaN): `s = 0` (or non-finite) gives the limit
/// `max(m − ŷ, 0)`; a result made slightly negative by cancellation far in the tail is
/// clamped to 0.
pub fn expected_improvement(mean: f64, sd: f64, min: f64) -> f64 {
    let d = min - mean;
    if sd.is_nan() || sd <= 0.0 || sd.is_infinite() {
        return d.max(0.0);
    }
    let z = d / sd;
    let ei = d * norm_cdf(z) + sd * norm_pdf(z);
    if ei.is_nan() { d.max(0.0) } else { ei.max(0.0) }
}

/// SPOT's `"ei"` target: `−log10(EI + 2.225e-308)`, the value the infill search minimizes.
pub fn neg_log10_ei(mean: f64, sd: f64, min: f64) -> f64 {
    -(expected_improvement(mean, sd, min) + DOUBLE_XMIN).log10()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// EI by quadrature of E[max(m − Y, 0)], Y ~ N(ŷ, s²): the definition, not the closed form.
    fn ei_by_quadrature(mean: f64, sd: f64, min: f64) -> f64 {
        let (a, b, steps) = (mean - 12.0 * sd, min.min(mean + 12.0 * sd), 200_000);
        if b <= a {
            return 0.0;
        }
        let h = (b - a) / steps as f64;
        let g = |y: f64| (min - y) * norm_pdf((y - mean) / sd) / sd;
        // Simpson's rule.
        let mut s = g(a) + g(b);
        for i in 1..steps {
            let w = if i % 2 == 1 { 4.0 } else { 2.0 };
            s += w * g(a + i as f64 * h);
        }
        s * h / 3.0
    }

    #[test]
    fn closed_form_matches_the_definition() {
        for &(m, s, min) in &[
            (0.0, 1.0, 0.0),
            (1.0, 0.5, 0.2),
            (-2.0, 3.0, 1.0),
            (5.0, 0.01, 4.99),
            (0.3, 2.0, -1.5),
        ] {
            let ei = expected_improvement(m, s, min);
            let q = ei_by_quadrature(m, s, min);
            assert!(
                (ei - q).abs() <= 1e-9 * q.abs().max(1e-12),
                "{m} {s} {min}: {ei} vs {q}"
            );
        }
        // At ŷ = m: EI = s·φ(0).
        assert!(
            (expected_improvement(2.0, 3.0, 2.0) - 3.0 / (2.0 * std::f64::consts::PI).sqrt()).abs()
                < 1e-15
        );
    }

    #[test]
    fn guards_give_finite_values() {
        assert_eq!(expected_improvement(1.0, 0.0, 3.0), 2.0);
        assert_eq!(expected_improvement(3.0, 0.0, 3.0), 0.0);
        assert_eq!(expected_improvement(4.0, 0.0, 3.0), 0.0);
        assert!((neg_log10_ei(3.0, 0.0, 3.0) - 307.652_669_984_683).abs() < 1e-9);
        let far = neg_log10_ei(1e6, 1.0, 0.0);
        assert!(far.is_finite() && far > 300.0);
        assert!(
            (neg_log10_ei(0.0, 1.0, 0.0) + (1.0 / (2.0 * std::f64::consts::PI).sqrt()).log10())
                .abs()
                < 1e-14
        );
    }
}
