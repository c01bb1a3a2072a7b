//! Descriptive statistics of a sample: R's quantiles and Tukey's box (what the validation
//! boxplot draws), and the best-so-far trace of a sequence of evaluations.

/// R's default quantile (type 7): linear interpolation between order statistics.
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let i = h.floor() as usize;
    let f = h - i as f64;
    if i + 1 < sorted.len() {
        sorted[i] + f * (sorted[i + 1] - sorted[i])
    } else {
        sorted[i]
    }
}

/// Tukey's box: quartiles, whiskers to the most extreme values within 1.5 IQR, outliers.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxStats {
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub low: f64,
    pub high: f64,
    pub outliers: Vec<f64>,
    pub mean: f64,
}

pub fn box_stats(values: &[f64]) -> Option<BoxStats> {
    if values.is_empty() {
        return None;
    }
    let mut s = values.to_vec();
    s.sort_by(f64::total_cmp);
    let (q1, median, q3) = (quantile(&s, 0.25), quantile(&s, 0.5), quantile(&s, 0.75));
    let iqr = q3 - q1;
    let (fence_lo, fence_hi) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
    let inside: Vec<f64> = s
        .iter()
        .copied()
        .filter(|v| *v >= fence_lo && *v <= fence_hi)
        .collect();
    Some(BoxStats {
        q1,
        median,
        q3,
        low: inside.first().copied().unwrap_or(q1),
        high: inside.last().copied().unwrap_or(q3),
        outliers: s
            .iter()
            .copied()
            .filter(|v| *v < fence_lo || *v > fence_hi)
            .collect(),
        mean: s.iter().sum::<f64>() / s.len() as f64,
    })
}

/// The steps of the best-so-far curve of `ys` (in evaluation order, `None` for a failure):
/// (index, new best) at every index where the best improves.
pub fn improvements(ys: impl IntoIterator<Item = Option<f64>>) -> Vec<(usize, f64)> {
    let mut best = f64::INFINITY;
    let mut out = Vec::new();
    for (i, y) in ys.into_iter().enumerate() {
        if let Some(y) = y
            && y < best
        {
            best = y;
            out.push((i, y));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_r_type_7() {
        // R: quantile(c(1, 2, 4, 8, 100), c(.25, .5, .75)) → 2, 4, 8
        let b = box_stats(&[8.0, 1.0, 100.0, 2.0, 4.0]).unwrap();
        assert_eq!((b.q1, b.median, b.q3), (2.0, 4.0, 8.0));
        assert_eq!(b.outliers, vec![100.0]);
        assert_eq!((b.low, b.high), (1.0, 8.0));
        // R: quantile(1:4, .25) → 1.75
        assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0], 0.25), 1.75);
    }

    #[test]
    fn improvements_skip_failures_and_ties() {
        let ys = [None, Some(5.0), Some(7.0), Some(5.0), None, Some(2.0)];
        assert_eq!(improvements(ys), vec![(1, 5.0), (5, 2.0)]);
        assert!(improvements([None, None]).is_empty());
    }
}
