//! e^x in f32, branch-free so that loops over it vectorize (swish and sigmoid call it for
//! every hidden unit of every pass; libm's scalar `expf` made swish runs 2–3× slower than
//! relu).
//!
//! Cephes' `expf` scheme: x = n·ln 2 + r with n = round(x·log₂e) and |r| ≤ ½ ln 2 (ln 2 split
//! in two parts for an exact reduction), e^r by Cephes' degree-5 minimax polynomial, 2ⁿ built
//! in the exponent bits. Relative error below 2·10⁻⁷ (about one f32 ulp), checked against f64.

/// Inputs are clamped here: above, 2ⁿ would leave the exponent range (e^88 ≈ 1.65·10³⁸ is
/// returned instead of a larger value or ∞); below, the result is at most 1.2·10⁻³⁸ anyway.
const HI: f32 = 88.0;
const LO: f32 = -87.3;

#[inline(always)]
pub fn exp(x: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    // 1.5·2²³: adding it rounds x·log₂e to an integer held in the low mantissa bits
    const SHIFT: f32 = 12_582_912.0;
    let x = x.clamp(LO, HI);
    let t = x * LOG2E + SHIFT;
    let n = t - SHIFT;
    let r = x - n * LN2_HI - n * LN2_LO;
    let mut p = 1.987_569_1e-4_f32;
    p = p * r + 1.398_199_9e-3;
    p = p * r + 8.333_452e-3;
    p = p * r + 4.166_579_6e-2;
    p = p * r + 1.666_666_5e-1;
    p = p * r + 0.5; // Cephes 5.0000001201e-1, which rounds to 0.5 in f32
    let er = p * (r * r) + r + 1.0;
    let n_int = (t.to_bits() as i32).wrapping_sub(0x4B40_0000);
    let scale = f32::from_bits(((n_int + 127) << 23) as u32);
    er * scale
}

/// 1 / (1 + e^−x).
#[inline(always)]
pub fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + exp(-x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_f64_exp_to_about_one_ulp() {
        let mut worst = 0.0f64;
        let mut x = -87.0f32;
        while x < 88.0 {
            let want = f64::from(x).exp();
            let got = f64::from(exp(x));
            worst = worst.max(((got - want) / want).abs());
            x += 0.0137;
        }
        assert!(worst < 2e-7, "max relative error {worst:e}");
        assert_eq!(exp(0.0), 1.0);
        assert!(exp(-200.0) < 1e-37 && exp(-200.0) >= 0.0);
        assert!(exp(200.0).is_finite() && exp(200.0) > 1e38);
        assert!(exp(f32::NAN).is_nan());
    }

    #[test]
    fn sigmoid_saturates_cleanly() {
        assert_eq!(sigmoid(0.0), 0.5);
        assert_eq!(sigmoid(100.0), 1.0);
        assert!(sigmoid(-100.0) < 1e-38);
        assert!((sigmoid(2.0) - 0.880_797_1).abs() < 1e-7);
    }
}
