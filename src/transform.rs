//! SPOT's transformations from the tuning scale to the natural scale.
//!
//! Bounds in a spec are written in the tuning scale, as in SPOT and SPOTMisc: `critic_lr` with
//! `transform = "10^x"` and bounds `[-5, -1]` is searched as log10(lr) in [-5, -1] and handed to
//! the objective as 1e-5 … 1e-1. The surrogate, the design and the duplicate tests all live in
//! the tuning scale; [`Transform::apply`] runs only when an objective is called.

use serde::{Deserialize, Serialize};
use std::fmt;

/// A named transformation. The names follow SPOTMisc (`trans_10pow` …); the spec also accepts
/// the short forms (`10^x`) and spotpython's names (`transform_power_10` …), see [`Transform::parse`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Transform {
    /// x
    #[serde(rename = "id")]
    Id,
    /// 10^x
    #[serde(rename = "10^x")]
    Pow10,
    /// 1 − 10^x; decreasing in x, for discount factors just below 1.
    #[serde(rename = "1-10^x")]
    OneMinusPow10,
    /// 2^x
    #[serde(rename = "2^x")]
    Pow2,
    /// round(10^x)
    #[serde(rename = "round(10^x)")]
    Pow10Round,
    /// round(2^x)
    #[serde(rename = "round(2^x)")]
    Pow2Round,
    /// round(2x)
    #[serde(rename = "round(2x)")]
    Mult2Round,
    /// round(2x − 1): odd numbers from x = 1, 2, …
    #[serde(rename = "round(2x-1)")]
    OddRound,
}

/// Every transform with the names it is known by, canonical name first.
pub const TRANSFORMS: &[(Transform, &[&str])] = &[
    (
        Transform::Id,
        &["id", "identity", "trans_id", "None", "none"],
    ),
    (
        Transform::Pow10,
        &["10^x", "trans_10pow", "transform_power_10", "pow10"],
    ),
    (
        Transform::OneMinusPow10,
        &["1-10^x", "trans_1minus10pow", "transform_1minus_power_10"],
    ),
    (
        Transform::Pow2,
        &["2^x", "trans_2pow", "transform_power_2", "pow2"],
    ),
    (
        Transform::Pow10Round,
        &["round(10^x)", "trans_10pow_round", "transform_power_10_int"],
    ),
    (
        Transform::Pow2Round,
        &["round(2^x)", "trans_2pow_round", "transform_power_2_int"],
    ),
    (
        Transform::Mult2Round,
        &["round(2x)", "trans_mult2_round", "transform_multby2_int"],
    ),
    (Transform::OddRound, &["round(2x-1)", "trans_odd_round"]),
];

impl Transform {
    /// Looks a transform up by any of its names (exact match, after removing spaces).
    pub fn parse(name: &str) -> Option<Transform> {
        let squeezed: String = name.chars().filter(|c| !c.is_whitespace()).collect();
        TRANSFORMS
            .iter()
            .find(|(_, names)| names.iter().any(|n| *n == squeezed))
            .map(|(t, _)| *t)
    }

    /// The canonical name, as written by `spotlang fmt` and shown in plans.
    pub fn name(self) -> &'static str {
        TRANSFORMS
            .iter()
            .find(|(t, _)| *t == self)
            .map_or("id", |(_, names)| names[0])
    }

    /// All names accepted for any transform, for "did you mean" and error listings.
    pub fn all_names() -> impl Iterator<Item = &'static str> {
        TRANSFORMS
            .iter()
            .flat_map(|(_, names)| names.iter().copied())
    }

    /// Maps a tuning-scale value to the natural scale.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Transform::Id => x,
            Transform::Pow10 => 10f64.powf(x),
            Transform::OneMinusPow10 => 1.0 - 10f64.powf(x),
            Transform::Pow2 => 2f64.powf(x),
            Transform::Pow10Round => 10f64.powf(x).round_ties_even(),
            Transform::Pow2Round => 2f64.powf(x).round_ties_even(),
            Transform::Mult2Round => (2.0 * x).round_ties_even(),
            Transform::OddRound => (2.0 * x - 1.0).round_ties_even(),
        }
    }

    /// Maps a natural-scale value back to the tuning scale, where the map is invertible
    /// (the rounded variants are inverted as if unrounded). `None` outside the image, e.g.
    /// `10^x` of a non-positive number.
    pub fn invert(self, v: f64) -> Option<f64> {
        let r = match self {
            Transform::Id => v,
            Transform::Pow10 | Transform::Pow10Round if v > 0.0 => v.log10(),
            Transform::OneMinusPow10 if v < 1.0 => (1.0 - v).log10(),
            Transform::Pow2 | Transform::Pow2Round if v > 0.0 => v.log2(),
            Transform::Mult2Round => v / 2.0,
            Transform::OddRound => (v + 1.0) / 2.0,
            _ => return None,
        };
        r.is_finite().then_some(r)
    }

    /// Whether the natural value is always an integer (the rounded variants).
    pub fn yields_integer(self) -> bool {
        matches!(
            self,
            Transform::Pow10Round
                | Transform::Pow2Round
                | Transform::Mult2Round
                | Transform::OddRound
        )
    }

    /// Whether the map is increasing in x (`1-10^x` is the only decreasing one), so the
    /// natural bounds of `[lower, upper]` are `[apply(lower), apply(upper)]` or swapped.
    pub fn is_increasing(self) -> bool {
        !matches!(self, Transform::OneMinusPow10)
    }

    /// Natural-scale image of the tuning interval `[lower, upper]`, ordered low to high.
    pub fn natural_bounds(self, lower: f64, upper: f64) -> (f64, f64) {
        let (a, b) = (self.apply(lower), self.apply(upper));
        if a <= b { (a, b) } else { (b, a) }
    }
}

impl fmt::Display for Transform {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for (t, names) in TRANSFORMS {
            for n in *names {
                assert_eq!(Transform::parse(n), Some(*t), "{n}");
            }
            assert_eq!(Transform::parse(t.name()), Some(*t));
        }
        assert_eq!(Transform::parse("1 - 10^x"), Some(Transform::OneMinusPow10));
        assert_eq!(Transform::parse("log"), None);
    }

    #[test]
    fn apply_and_invert() {
        assert_eq!(Transform::Pow10.apply(-3.0), 1e-3);
        assert!((Transform::OneMinusPow10.apply(-2.0) - 0.99).abs() < 1e-15);
        assert_eq!(Transform::Pow2Round.apply(3.0), 8.0);
        assert_eq!(Transform::OddRound.apply(3.0), 5.0);
        for t in [
            Transform::Id,
            Transform::Pow10,
            Transform::OneMinusPow10,
            Transform::Pow2,
        ] {
            let x = -1.25;
            let back = t.invert(t.apply(x)).unwrap();
            assert!((back - x).abs() < 1e-12, "{t}");
        }
        assert_eq!(Transform::Pow10.invert(0.0), None);
        assert_eq!(Transform::OneMinusPow10.invert(1.0), None);
        assert_eq!(
            Transform::OneMinusPow10.natural_bounds(-4.0, -0.3).0,
            1.0 - 10f64.powf(-0.3)
        );
    }
}
