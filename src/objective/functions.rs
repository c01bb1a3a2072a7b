//! Classic test functions (sphere, Branin, Rosenbrock, Hartmann-6) and their noisy variants.
//!
//! They take their variables as `x1` … `xk` in order (extra parameters, such as a fixed
//! `noise_sd`, are ignored by the noise-free ones). The noisy variants add N(0, noise_sd²)
//! drawn from a ChaCha8 generator seeded by the evaluation seed, so an evaluation is a pure
//! function of `(params, seed)`. The noise-free functions are public so benchmarks and tests can
//! score a recommended point by its true value.

use super::{EvalError, Evaluation, Objective, get_f64};
use crate::value::Params;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::PI;

/// The built-in test functions' names, as a spec's `objective` writes them.
pub const NAMES: &[&str] = &[
    "sphere",
    "sphere_noisy",
    "branin",
    "branin_noisy",
    "rosenbrock",
    "rosenbrock_noisy",
    "hartmann6",
    "hartmann6_noisy",
];

/// Noise level of the `_noisy` variants when the spec fixes no `noise_sd`: N(0, 1), the
/// setting of the noisy Rosenbrock baseline.
pub const DEFAULT_NOISE_SD: f64 = 1.0;

/// Global minimum of Branin (attained at (−π, 12.275), (π, 2.275), (9.42478, 2.475)).
pub const BRANIN_MIN: f64 = 0.397_887_357_729_738_2;
/// Global minimum of Hartmann-6 on [0, 1]^6.
pub const HARTMANN6_MIN: f64 = -3.322_368_011_415_515;
/// Where Hartmann-6 attains its minimum.
pub const HARTMANN6_ARGMIN: [f64; 6] = [
    0.201_689_51,
    0.150_010_70,
    0.476_873_98,
    0.275_332_43,
    0.311_651_62,
    0.657_300_53,
];

/// Σ xᵢ².
pub fn sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

/// Branin–Hoo with the standard constants a = 1, b = 5.1/(4π²), c = 5/π, r = 6, s = 10,
/// t = 1/(8π); usual domain x1 ∈ [−5, 10], x2 ∈ [0, 15].
pub fn branin(x1: f64, x2: f64) -> f64 {
    let (a, b, c, r, s, t) = (
        1.0,
        5.1 / (4.0 * PI * PI),
        5.0 / PI,
        6.0,
        10.0,
        1.0 / (8.0 * PI),
    );
    a * (x2 - b * x1 * x1 + c * x1 - r).powi(2) + s * (1.0 - t) * x1.cos() + s
}

/// Σ 100 (xᵢ₊₁ − xᵢ²)² + (1 − xᵢ)², minimum 0 at (1, …, 1).
pub fn rosenbrock(x: &[f64]) -> f64 {
    x.windows(2)
        .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
        .sum()
}

const H6_ALPHA: [f64; 4] = [1.0, 1.2, 3.0, 3.2];
const H6_A: [[f64; 6]; 4] = [
    [10.0, 3.0, 17.0, 3.5, 1.7, 8.0],
    [0.05, 10.0, 17.0, 0.1, 8.0, 14.0],
    [3.0, 3.5, 1.7, 10.0, 17.0, 8.0],
    [17.0, 8.0, 0.05, 10.0, 0.1, 14.0],
];
const H6_P: [[f64; 6]; 4] = [
    [1312.0, 1696.0, 5569.0, 124.0, 8283.0, 5886.0],
    [2329.0, 4135.0, 8307.0, 3736.0, 1004.0, 9991.0],
    [2348.0, 1451.0, 3522.0, 2883.0, 3047.0, 6650.0],
    [4047.0, 8828.0, 8732.0, 5743.0, 1091.0, 381.0],
];

/// Hartmann-6: −Σᵢ αᵢ exp(−Σⱼ Aᵢⱼ (xⱼ − Pᵢⱼ)²) with P in units of 1e-4; domain [0, 1]^6.
pub fn hartmann6(x: &[f64; 6]) -> f64 {
    -(0..4)
        .map(|i| {
            let inner: f64 = (0..6)
                .map(|j| H6_A[i][j] * (x[j] - H6_P[i][j] * 1e-4).powi(2))
                .sum();
            H6_ALPHA[i] * (-inner).exp()
        })
        .sum::<f64>()
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Sphere,
    Branin,
    Rosenbrock,
    Hartmann6,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Sphere => "sphere",
            Kind::Branin => "branin",
            Kind::Rosenbrock => "rosenbrock",
            Kind::Hartmann6 => "hartmann6",
        }
    }

    /// Evaluates the noise-free function at `x`, checking its dimension.
    fn value(self, x: &[f64]) -> Result<f64, EvalError> {
        let wrong = |want: &str| {
            EvalError::Invalid(format!(
                "{} takes {want} variables x1…, got {}",
                self.name(),
                x.len()
            ))
        };
        match self {
            Kind::Sphere if !x.is_empty() => Ok(sphere(x)),
            Kind::Sphere => Err(wrong("at least 1")),
            Kind::Rosenbrock if x.len() >= 2 => Ok(rosenbrock(x)),
            Kind::Rosenbrock => Err(wrong("at least 2")),
            Kind::Branin => match x {
                [a, b] => Ok(branin(*a, *b)),
                _ => Err(wrong("2")),
            },
            Kind::Hartmann6 => {
                let x: &[f64; 6] = x.try_into().map_err(|_| wrong("6"))?;
                Ok(hartmann6(x))
            }
        }
    }
}

/// One test function, optionally with seeded Gaussian noise.
#[derive(Debug, Clone, Copy)]
pub struct TestFunction {
    kind: Kind,
    noisy: bool,
}

/// Collects `x1, x2, …` from the parameters, in order, up to the first missing index.
fn vector(params: &Params) -> Result<Vec<f64>, EvalError> {
    let mut out = Vec::new();
    for i in 1.. {
        let name = format!("x{i}");
        if !params.contains_key(&name) {
            break;
        }
        out.push(get_f64(params, &name, None)?);
    }
    Ok(out)
}

impl Objective for TestFunction {
    fn evaluate(&self, params: &Params, seed: u64) -> Result<Evaluation, EvalError> {
        let x = vector(params)?;
        let mut y = self.kind.value(&x)?;
        if self.noisy {
            let sd = get_f64(params, "noise_sd", Some(DEFAULT_NOISE_SD))?;
            if !(sd.is_finite() && sd >= 0.0) {
                return Err(EvalError::Invalid(format!(
                    "`noise_sd` must be a finite number ≥ 0, got {sd}"
                )));
            }
            let z: f64 = StandardNormal.sample(&mut ChaCha8Rng::seed_from_u64(seed));
            y += sd * z;
        }
        Ok(Evaluation::value(y))
    }
}

/// The test function called `name`, or `None` if no built-in function has that name.
pub fn build(name: &str) -> Option<Box<dyn Objective>> {
    let (base, noisy) = match name.strip_suffix("_noisy") {
        Some(b) => (b, true),
        None => (name, false),
    };
    let kind = match base {
        "sphere" => Kind::Sphere,
        "branin" => Kind::Branin,
        "rosenbrock" => Kind::Rosenbrock,
        "hartmann6" => Kind::Hartmann6,
        _ => return None,
    };
    Some(Box::new(TestFunction { kind, noisy }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::value::Value;

    fn params(x: &[f64]) -> Params {
        x.iter()
            .enumerate()
            .map(|(i, v)| (format!("x{}", i + 1), Value::Num(*v)))
            .collect()
    }

    #[test]
    fn known_optima() {
        for (x1, x2) in [(-PI, 12.275), (PI, 2.275), (9.42478, 2.475)] {
            assert!((branin(x1, x2) - BRANIN_MIN).abs() < 1e-5, "{x1} {x2}");
        }
        assert!((hartmann6(&HARTMANN6_ARGMIN) - HARTMANN6_MIN).abs() < 1e-5);
        assert_eq!(rosenbrock(&[1.0; 6]), 0.0);
        assert_eq!(sphere(&[0.0; 3]), 0.0);
        // Values away from the optimum, computed by hand from the definitions.
        assert_eq!(rosenbrock(&[0.0, 0.0]), 1.0);
        assert!((branin(0.0, 0.0) - (36.0 + 10.0 * (1.0 - 1.0 / (8.0 * PI)) + 10.0)).abs() < 1e-12);
        assert!(hartmann6(&[0.0; 6]) > HARTMANN6_MIN);
    }

    #[test]
    fn built_objectives_read_x1_to_xk() {
        let f = build("rosenbrock").expect("built-in");
        assert_eq!(
            f.evaluate(&params(&[0.0, 0.0, 1.0]), 1).unwrap().y,
            101.0 + 1.0
        );
        let b = build("branin").expect("built-in");
        assert!(matches!(
            b.evaluate(&params(&[1.0]), 1),
            Err(EvalError::Invalid(_))
        ));
        assert!(build("nonesuch").is_none());
        for n in NAMES {
            assert!(build(n).is_some(), "{n}");
        }
    }

    #[test]
    fn noise_comes_from_the_seed_only() {
        let f = build("sphere_noisy").expect("built-in");
        let mut p = params(&[1.0, 2.0]);
        p.insert("noise_sd".into(), Value::Num(0.5));
        let a = f.evaluate(&p, 3).unwrap().y;
        assert_eq!(a, f.evaluate(&p, 3).unwrap().y);
        assert_ne!(a, f.evaluate(&p, 4).unwrap().y);
        assert_ne!(a, 5.0);
        // Over many seeds the noise has mean ≈ 0 and sd ≈ noise_sd.
        let ys: Vec<f64> = (0..4000)
            .map(|s| f.evaluate(&p, s).unwrap().y - 5.0)
            .collect();
        let (mean, sd) = crate::moments::mean_sd(&ys);
        assert!(mean.abs() < 0.05, "{mean}");
        assert!((sd - 0.5).abs() < 0.03, "{sd}");
        p.insert("noise_sd".into(), Value::Num(0.0));
        assert_eq!(f.evaluate(&p, 9).unwrap().y, 5.0);
    }
}
