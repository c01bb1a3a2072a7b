//! Sample mean and standard deviation: the one implementation the engine's imputation and
//! ranking, the analysis and the reports use. A leaf: it depends on nothing else in the crate.

/// The arithmetic mean (NaN for no values).
pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// The sample standard deviation, denominator n − 1 (R's `sd`, numpy's `ddof=1`); NaN below
/// two values.
pub fn sd(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return f64::NAN;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// Mean and sample standard deviation, the sd of a single value taken as 0 (R gives NA), as
/// the engine needs them for imputation and for the best configuration by mean.
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let sd = if v.len() < 2 { 0.0 } else { sd(v) };
    (mean(v), sd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_sample_sd() {
        assert_eq!(mean(&[1.0, 2.0, 6.0]), 3.0);
        assert!(mean(&[]).is_nan());
        // (4 + 1 + 9) / 2 = 7.
        assert_eq!(sd(&[1.0, 2.0, 6.0]), 7f64.sqrt());
        assert!(sd(&[1.0]).is_nan());
        assert_eq!(mean_sd(&[4.0]), (4.0, 0.0));
        assert_eq!(mean_sd(&[3.0, 5.0]), (4.0, 2f64.sqrt()));
    }
}
