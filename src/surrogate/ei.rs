//! Expected improvement and the value SPOT's infill search minimizes (its Kriging prediction
//! with `target = "ei"`).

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

/// Below this standardized improvement z = (ŷ − m)/s, [`neg_log10_ei`] leaves SPOT's closed
/// form for the log-space one. At z = −5 both agree to about 1e-12 relative.
pub const TAIL_Z: f64 = -5.0;

/// SPOT's `"ei"` target: `−log10(EI + 2.225e-308)`, the value the infill search minimizes.
///
/// Deviation (D11): for z < [`TAIL_Z`] the value is computed in log space,
/// `log EI = log s + log φ(z) + log(1 − |z|·Φ(z)/φ(z))`, with the Mills ratio `Φ(z)/φ(z)`
/// from `erfc` up to |z| = 37 and its asymptotic series beyond. SPOT's closed form subtracts
/// two nearly equal terms there: it loses every digit around z ≈ −8 and is clamped to 0
/// further out, so wherever the model expects no improvement the search surface is numerical
/// noise or flat at 307.65, and a search that has converged on one basin cannot rank the
/// places it has not looked at. Above `TAIL_Z` the values are SPOT's.
pub fn neg_log10_ei(mean: f64, sd: f64, min: f64) -> f64 {
    let d = min - mean;
    if sd.is_finite() && sd > 0.0 && d / sd < TAIL_Z {
        let t = -d / sd;
        let ln_phi = -0.5 * t * t - 0.5 * (2.0 * std::f64::consts::PI).ln();
        // 1 − t·Φ(−t)/φ(t) ≈ 1/t² − 3/t⁴ + 15/t⁶ − 105/t⁸ for large t; below 37 the erfc route
        // keeps about 13 digits (the cancellation costs t² ulps).
        let h = if t < 37.0 {
            1.0 - t * norm_cdf(-t) / norm_pdf(t)
        } else {
            let u = 1.0 / (t * t);
            u * (1.0 - u * (3.0 - u * (15.0 - 105.0 * u)))
        };
        let v = -(sd.ln() + ln_phi + h.ln()) / std::f64::consts::LN_10;
        if v.is_finite() {
            return v;
        }
    }
    -(expected_improvement(mean, sd, min) + DOUBLE_XMIN).log10()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫_a^b g by Simpson's rule on `steps` (even) intervals.
    fn simpson(g: impl Fn(f64) -> f64, a: f64, b: f64, steps: usize) -> f64 {
        let h = (b - a) / steps as f64;
        let mut s = g(a) + g(b);
        for i in 1..steps {
            let w = if i % 2 == 1 { 4.0 } else { 2.0 };
            s += w * g(a + i as f64 * h);
        }
        s * h / 3.0
    }

    /// EI by quadrature of E[max(m − Y, 0)], Y ~ N(ŷ, s²): the definition, not the closed form.
    fn ei_by_quadrature(mean: f64, sd: f64, min: f64) -> f64 {
        let (a, b) = (mean - 12.0 * sd, min.min(mean + 12.0 * sd));
        if b <= a {
            return 0.0;
        }
        simpson(
            |y| (min - y) * norm_pdf((y - mean) / sd) / sd,
            a,
            b,
            200_000,
        )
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

    /// The log-space tail continues the closed form at the switch and follows the quadrature
    /// of the definition (done in log space by factoring out φ(z)) far beyond it.
    #[test]
    fn tail_is_continuous_and_accurate() {
        let below = neg_log10_ei(0.0, 1.0, TAIL_Z - 1e-9);
        let above = neg_log10_ei(0.0, 1.0, TAIL_Z + 1e-9);
        assert!((below - above).abs() < 1e-8, "{below} vs {above}");
        // EI(z)/φ(z) = E[max(z − Y, 0)]/φ(z) by Simpson on the tail, for z = −10, −20, −40.
        for &z in &[-10.0f64, -20.0, -40.0] {
            let t = -z;
            // ∫_t^∞ (y − t) φ(y)/φ(t) dy with y = t + u: ∫_0^∞ u·exp(−t·u − u²/2) du.
            let ratio = simpson(|u| u * (-t * u - 0.5 * u * u).exp(), 0.0, 40.0 / t, 400_000);
            let want = -(ratio.ln() - 0.5 * t * t - 0.5 * (2.0 * std::f64::consts::PI).ln())
                / std::f64::consts::LN_10;
            let got = neg_log10_ei(0.0, 1.0, z);
            assert!((got - want).abs() < 1e-9 * want, "z {z}: {got} vs {want}");
        }
        // Further out, where SPOT's value would be the flat 307.65, the ranking survives:
        // a larger sd or a smaller mean is still better.
        assert!(neg_log10_ei(0.0, 0.01, -1.0) > 307.7);
        assert!(neg_log10_ei(0.0, 0.011, -1.0) < neg_log10_ei(0.0, 0.01, -1.0));
        assert!(neg_log10_ei(-0.1, 0.01, -1.0) < neg_log10_ei(0.0, 0.01, -1.0));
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
