//! Axis ticks chosen here rather than by plotters: enough labelled ticks on a log axis, none
//! above a panel's head room, "nice" steps for the parallel-coordinates axes.

use plotters::coord::ranged1d::{AsRangedCoord, DefaultFormatting, KeyPointHint, Ranged};

/// An axis with the ticks chosen here: plotters labels too few on a log axis, and would draw
/// ticks above a panel's head room that have no label.
pub(super) struct Ticked<R: Ranged<ValueType = f64>> {
    inner: R,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl<R: Ranged<ValueType = f64>> Ranged for Ticked<R> {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }

    fn axis_pixel_range(&self, limit: (i32, i32)) -> std::ops::Range<i32> {
        self.inner.axis_pixel_range(limit)
    }
}

pub(super) fn ticked<R>(range: R, bold: Vec<f64>, light: Vec<f64>) -> Ticked<R::CoordDescType>
where
    R: AsRangedCoord<Value = f64>,
    R::CoordDescType: Ranged<ValueType = f64>,
{
    Ticked {
        inner: range.into(),
        bold,
        light,
    }
}

/// Ticks of a log axis over [lo, hi], 0 < lo < hi: labelled ones at 1, 2 and 5 × 10^k (at
/// every multiple when that gives fewer than three; at powers of ten, thinned, over many
/// decades), minor grid lines at the other multiples.
pub(super) fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    // Decades of f64 only (a subnormal `lo` rounded to 0 must not make the loop endless).
    let (a, b) = (
        (lo.log10().floor() as i32).max(-330),
        (hi.log10().ceil() as i32).min(310),
    );
    let mut all: Vec<(u32, f64)> = Vec::new();
    for e in a..=b {
        for m in 1..=9u32 {
            let v = f64::from(m) * 10f64.powi(e);
            if v >= lo && v <= hi {
                all.push((m, v));
            }
        }
    }
    let pick = |keep: &[u32]| -> Vec<f64> {
        all.iter()
            .filter(|(m, _)| keep.contains(m))
            .map(|&(_, v)| v)
            .collect()
    };
    let mut bold = pick(&[1, 2, 5]);
    if bold.len() < 3 {
        bold = pick(&[1, 2, 3, 4, 5, 6, 7, 8, 9]);
    }
    if bold.len() > 12 {
        let powers = pick(&[1]);
        let step = powers.len().div_ceil(8).max(1);
        bold = powers.into_iter().step_by(step).collect();
    }
    let light = if all.len() > 200 {
        Vec::new()
    } else {
        all.iter()
            .map(|&(_, v)| v)
            .filter(|v| !bold.contains(v))
            .collect()
    };
    (bold, light)
}

/// "Nice" ticks (1, 2, 5 × 10^k steps) covering [lo, hi].
pub(super) fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return vec![lo];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| (hi - lo) / s <= target as f64)
        .unwrap_or(10.0 * mag);
    let start = (lo / step).ceil() as i64;
    let end = (hi / step).floor() as i64;
    (start..=end).map(|i| i as f64 * step).collect()
}

/// Exponents in [lo, hi] of a log10 axis: the integers, or log10 of 1, 2, 5 × 10^k (of every
/// multiple, if need be) where fewer than three integers fall inside.
pub(super) fn decade_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let whole = integer_ticks(lo, hi);
    if whole.len() >= 3 || !(lo.is_finite() && hi.is_finite()) || hi - lo > 600.0 {
        return whole;
    }
    log_ticks(10f64.powf(lo), 10f64.powf(hi))
        .0
        .into_iter()
        .map(f64::log10)
        .filter(|e| *e >= lo - 1e-12 && *e <= hi + 1e-12)
        .collect()
}

/// Integer exponents in [lo, hi], thinned to at most 7.
pub(super) fn integer_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (a, b) = (lo.ceil() as i64, hi.floor() as i64);
    if b < a {
        return vec![];
    }
    let step = ((b - a) / 6 + 1).max(1);
    (a..=b).step_by(step as usize).map(|v| v as f64).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_axes_get_enough_labelled_ticks() {
        // 0.25 … 1: 0.3, 0.4, … (every multiple), not just 1.
        let (bold, _) = log_ticks(0.25, 1.0);
        assert!(bold.len() >= 3, "{bold:?}");
        assert!(bold.iter().all(|v| (0.25..=1.0).contains(v)));
        // 0.16 … 160: 1, 2, 5 × 10^k.
        let (bold, light) = log_ticks(0.16, 160.0);
        assert_eq!(bold.len(), 9, "{bold:?}");
        assert!(light.contains(&3.0) && !light.contains(&2.0));
        // Hundreds of decades, or a subnormal end: few ticks, quickly.
        let (bold, _) = log_ticks(1e-300, 1e300);
        assert!(bold.len() <= 10, "{bold:?}");
        let (bold, _) = log_ticks(0.0, 10.0);
        assert!(bold.len() <= 12, "{bold:?}");
        let e = decade_ticks(-0.6, 0.0);
        assert!(e.len() >= 3, "{e:?}");
    }

    #[test]
    fn nice_ticks_cover_the_range() {
        assert_eq!(
            nice_ticks(0.0, 10.0, 5),
            vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
        );
        assert_eq!(
            nice_ticks(8.0, 256.0, 5),
            vec![50.0, 100.0, 150.0, 200.0, 250.0]
        );
        assert_eq!(
            integer_ticks(-5.0, -1.0),
            vec![-5.0, -4.0, -3.0, -2.0, -1.0]
        );
    }
}
