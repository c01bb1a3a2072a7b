//! The statistics of the book's severity analysis (SPOT's `spotSeverity`, `getSampleSize`):
//! a one-sided test of "the candidate is no better than the baseline", its power at a relevant
//! difference Δ, effect sizes, Mayo's post-data severity and the sample size for (α, β, Δ).
//!
//! Smaller objective values are better, so the differences are d_i = baseline_i − candidate_i
//! and a positive mean difference favours the candidate. The test is H0: μ ≤ 0 against
//! H1: μ > 0, with the standard error s_d/√n and the normal distribution, as in the book;
//! Student's t with n − 1 degrees of freedom is the option. Unpaired samples use the pooled
//! standard deviation s_p with the standard error s_p·√(1/n₁ + 1/n₂) and n₁ + n₂ − 2 degrees of
//! freedom, which for n₁ = n₂ = n is `spotSeverity(paired = FALSE)`'s σ·√2/√n.
//!
//! Distributions come from `statrs`; the noncentral t (power in the t setting), which `statrs`
//! lacks, is summed here from the regularized incomplete beta function.

use crate::moments::mean;
use serde::{Serialize, Serializer};
use statrs::distribution::{Continuous, ContinuousCDF, Normal, StudentsT};
use statrs::function::beta::checked_beta_reg;
use statrs::function::gamma::ln_gamma;

/// Why two samples cannot be compared.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatsError {
    #[error("{what} needs at least 2 values, got {got}")]
    TooFew { what: &'static str, got: usize },
    #[error("paired samples must have equal length (baseline {baseline}, candidate {candidate})")]
    Unpaired { baseline: usize, candidate: usize },
    #[error("{0} must lie strictly between 0 and 1, got {1}")]
    Probability(&'static str, f64),
    #[error("the samples contain a value that is not a finite number")]
    NotFinite,
    #[error("Δ must be a finite number, got {0}")]
    Delta(f64),
}

/// Which sampling distribution the test statistic is referred to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Dist {
    /// The standard normal distribution (the book's setting).
    Z,
    /// Student's t with the test's degrees of freedom.
    T,
}

/// The settings of one comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    pub alpha: f64,
    pub beta: f64,
    /// The relevant difference Δ; without it power, severity and sample size are not computed.
    pub delta: Option<f64>,
    pub dist: Dist,
    pub paired: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            alpha: 0.05,
            beta: 0.2,
            delta: None,
            dist: Dist::Z,
            paired: true,
        }
    }
}

/// The outcome of the test of H0: μ ≤ 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Decision {
    /// H0 rejected: the data speak for an improvement of the candidate.
    Reject,
    /// H0 not rejected.
    FailToReject,
}

impl Decision {
    pub fn rejected(self) -> bool {
        self == Decision::Reject
    }

    pub fn label(self) -> &'static str {
        match self {
            Decision::Reject => "reject H0",
            Decision::FailToReject => "do not reject H0",
        }
    }
}

/// Everything `spotlang compare` and the report's Table 11.3 show. Keys are the report's; values
/// that are undefined for the data (a zero standard deviation, no Δ) are `null`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    pub paired: bool,
    pub dist: Dist,
    pub alpha: f64,
    pub beta: f64,
    pub delta: Option<f64>,
    /// Observations per sample behind the standard error: the number of pairs, or for
    /// unpaired samples the harmonic mean 2/(1/n₁ + 1/n₂) (n₁ when the sizes are equal).
    #[serde(serialize_with = "integral_as_int")]
    pub n: f64,
    pub n_baseline: usize,
    pub n_candidate: usize,
    pub mean_baseline: f64,
    pub sd_baseline: f64,
    pub mean_candidate: f64,
    pub sd_candidate: f64,
    /// x̄ = mean(baseline) − mean(candidate) (positive favours the candidate).
    pub mean_diff: f64,
    /// s_d of the differences (paired) or the pooled standard deviation s_p (unpaired).
    pub sd_diff: f64,
    pub std_error: f64,
    /// Degrees of freedom of the t setting (also reported for z, unused there).
    pub df: f64,
    pub statistic: f64,
    /// z_{1−α} or t_{1−α, df}.
    pub critical: f64,
    /// c = critical · std_error: the smallest mean difference that rejects H0.
    pub cutoff: f64,
    pub p_value: f64,
    pub decision: Decision,
    /// Power of the test at μ = Δ.
    pub power: Option<f64>,
    pub cohens_d: Option<f64>,
    pub hedges_g: Option<f64>,
    /// Severity of the decision at Δ: SEV(μ > Δ) after a rejection, SEV(μ ≤ Δ) otherwise.
    pub severity: Option<f64>,
    /// n = 2·(z_{1−α} + z_{1−β})²·s_d²/Δ² per algorithm (real-valued; round up to use it).
    pub sample_size: Option<f64>,
}

fn integral_as_int<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.fract() == 0.0 && v.abs() < 9.0e15 {
        s.serialize_u64(*v as u64)
    } else {
        s.serialize_f64(*v)
    }
}

/// Sample standard deviation (denominator n − 1), as R's `sd` and numpy's `ddof=1`.
///
/// A spread at rounding level (≤ 1e-12 of the largest |value|, e.g. identical values whose
/// mean is not exactly representable) is reported as exactly 0, so a noise-free objective's
/// replicates do not turn into an effect size of 1e15.
pub fn sd(v: &[f64]) -> f64 {
    let s = crate::moments::sd(v);
    if s.is_nan() {
        return s;
    }
    let scale = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    if s <= 1e-12 * scale { 0.0 } else { s }
}

fn std_normal() -> Normal {
    Normal::new(0.0, 1.0).expect("the standard normal has valid parameters")
}

/// Standard normal quantile z_p.
pub fn z_quantile(p: f64) -> f64 {
    std_normal().inverse_cdf(p)
}

/// The test statistic's reference distribution, standardized.
#[derive(Debug, Clone, Copy)]
enum Reference {
    Z(Normal),
    T(StudentsT),
}

impl Reference {
    fn new(dist: Dist, df: f64) -> Reference {
        match dist {
            Dist::Z => Reference::Z(std_normal()),
            Dist::T => Reference::T(
                StudentsT::new(0.0, 1.0, df).expect("df > 0 is checked before (n ≥ 2)"),
            ),
        }
    }

    fn cdf(&self, x: f64) -> f64 {
        match self {
            _ if x == f64::INFINITY => 1.0,
            _ if x == f64::NEG_INFINITY => 0.0,
            Reference::Z(n) => n.cdf(x),
            Reference::T(t) => t.cdf(x),
        }
    }

    fn sf(&self, x: f64) -> f64 {
        match self {
            _ if x == f64::INFINITY => 0.0,
            _ if x == f64::NEG_INFINITY => 1.0,
            Reference::Z(n) => n.sf(x),
            Reference::T(t) => t.sf(x),
        }
    }

    fn pdf(&self, x: f64) -> f64 {
        match self {
            Reference::Z(n) => n.pdf(x),
            Reference::T(t) => t.pdf(x),
        }
    }

    fn quantile(&self, p: f64) -> f64 {
        match self {
            Reference::Z(n) => n.inverse_cdf(p),
            Reference::T(t) => t.inverse_cdf(p),
        }
    }
}

/// CDF of the noncentral t distribution with `df` degrees of freedom and noncentrality `ncp`,
/// by the Poisson-weighted incomplete-beta series (Lenth 1989, AS 243):
/// F(t) = Φ(−δ) + ½ Σ_j [P_j I_x(j + ½, ν/2) + Q_j I_x(j + 1, ν/2)], x = t²/(t² + ν), for t ≥ 0,
/// and F(t; ν, δ) = 1 − F(−t; ν, −δ) for t < 0.
pub fn noncentral_t_cdf(t: f64, df: f64, ncp: f64) -> f64 {
    if t.is_nan() || df.is_nan() || ncp.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    if t == f64::INFINITY {
        return 1.0;
    }
    if t == f64::NEG_INFINITY {
        return 0.0;
    }
    if t < 0.0 {
        return 1.0 - noncentral_t_cdf_nonneg(-t, df, -ncp);
    }
    noncentral_t_cdf_nonneg(t, df, ncp)
}

fn noncentral_t_cdf_nonneg(t: f64, df: f64, ncp: f64) -> f64 {
    let base = std_normal().cdf(-ncp);
    if t == 0.0 {
        return base;
    }
    let x = t * t / (t * t + df);
    let lambda = ncp * ncp / 2.0;
    let b = df / 2.0;
    let ibeta = |a: f64| checked_beta_reg(a, b, x).unwrap_or(f64::NAN);
    if lambda == 0.0 {
        return (base + 0.5 * ibeta(0.5)).clamp(0.0, 1.0);
    }
    // The Poisson(λ) weights are negligible beyond λ + 20√λ + 40.
    let last = (lambda + 20.0 * lambda.sqrt() + 40.0).ceil() as usize;
    let ln_lambda = lambda.ln();
    let ln_half_ncp_abs = (ncp.abs() / std::f64::consts::SQRT_2).ln();
    let sign = ncp.signum();
    let mut sum = 0.0;
    for j in 0..=last {
        let jf = j as f64;
        let ln_common = -lambda + jf * ln_lambda;
        let p = (ln_common - ln_gamma(jf + 1.0)).exp();
        let q = sign * (ln_half_ncp_abs + ln_common - ln_gamma(jf + 1.5)).exp();
        sum += p * ibeta(jf + 0.5) + q * ibeta(jf + 1.0);
    }
    (base + 0.5 * sum).clamp(0.0, 1.0)
}

/// The parts of a one-sided test that do not depend on the raw samples: what severity and
/// power curves are drawn from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Test {
    pub mean_diff: f64,
    pub std_error: f64,
    pub df: f64,
    pub dist: Dist,
    pub alpha: f64,
}

impl Test {
    fn reference(&self) -> Reference {
        Reference::new(self.dist, self.df)
    }

    /// z_{1−α} or t_{1−α, df}.
    pub fn critical(&self) -> f64 {
        self.reference().quantile(1.0 - self.alpha)
    }

    /// (x̄ − μ)/se, with the degenerate se = 0 mapped to ±∞ (or 0 when x̄ = μ).
    fn standardized(&self, mu: f64) -> f64 {
        let num = self.mean_diff - mu;
        if self.std_error > 0.0 {
            num / self.std_error
        } else if num > 0.0 {
            f64::INFINITY
        } else if num < 0.0 {
            f64::NEG_INFINITY
        } else {
            0.0
        }
    }

    /// Density of x̄ at `x` when the true mean difference is `mu`: the reference
    /// distribution scaled by the standard error (what the severity plot draws); 0 when the
    /// standard error is 0.
    pub fn density_at(&self, x: f64, mu: f64) -> f64 {
        let se = self.std_error;
        if !(se > 0.0 && se.is_finite()) {
            return 0.0;
        }
        self.reference().pdf((x - mu) / se) / se
    }

    pub fn statistic(&self) -> f64 {
        self.standardized(0.0)
    }

    pub fn p_value(&self) -> f64 {
        self.reference().sf(self.statistic())
    }

    pub fn decision(&self) -> Decision {
        if self.statistic() > self.critical() {
            Decision::Reject
        } else {
            Decision::FailToReject
        }
    }

    /// Probability of rejecting H0 when the true mean difference is `mu`:
    /// Φ(μ/se − z_{1−α}) for z, 1 − T_df(t_{1−α}; ncp = μ/se) for t.
    pub fn power_at(&self, mu: f64) -> f64 {
        if self.std_error <= 0.0 {
            return if mu > 0.0 { 1.0 } else { 0.0 };
        }
        let shift = mu / self.std_error;
        match self.dist {
            Dist::Z => std_normal().cdf(shift - self.critical()),
            Dist::T => 1.0 - noncentral_t_cdf(self.critical(), self.df, shift),
        }
    }

    /// Mayo's severity of this test's decision for the discrepancy `mu`: after a rejection the
    /// severity of "μ > mu", F((x̄ − mu)/se); otherwise the severity of "μ ≤ mu",
    /// 1 − F((x̄ − mu)/se).
    pub fn severity_at(&self, mu: f64) -> f64 {
        let z = self.standardized(mu);
        match self.decision() {
            Decision::Reject => self.reference().cdf(z),
            Decision::FailToReject => self.reference().sf(z),
        }
    }
}

/// Sample size per algorithm that detects Δ with error rates (α, β) for a standard deviation
/// `sd`: n = 2·(z_{1−α} + z_{1−β})²·sd²/Δ² (SPOT `getSampleSize`, one-sided).
pub fn sample_size(alpha: f64, beta: f64, sd: f64, delta: f64) -> f64 {
    let z = z_quantile(1.0 - alpha) + z_quantile(1.0 - beta);
    2.0 * z * z * sd * sd / (delta * delta)
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// Compares `baseline` with `candidate` (smaller is better): the test, its power at Δ, the
/// effect sizes, the severity of the decision at Δ and the sample size for (α, β, Δ).
pub fn compare(
    baseline: &[f64],
    candidate: &[f64],
    opts: &Options,
) -> Result<Comparison, StatsError> {
    for (name, p) in [("alpha", opts.alpha), ("beta", opts.beta)] {
        if !(p > 0.0 && p < 1.0) {
            return Err(StatsError::Probability(name, p));
        }
    }
    if let Some(d) = opts.delta
        && !d.is_finite()
    {
        return Err(StatsError::Delta(d));
    }
    if baseline.iter().chain(candidate).any(|v| !v.is_finite()) {
        return Err(StatsError::NotFinite);
    }
    for (what, v) in [("the baseline", baseline), ("the candidate", candidate)] {
        if v.len() < 2 {
            return Err(StatsError::TooFew { what, got: v.len() });
        }
    }
    let (n1, n2) = (baseline.len(), candidate.len());
    let (m1, m2) = (mean(baseline), mean(candidate));
    let (s1, s2) = (sd(baseline), sd(candidate));
    let (n, mean_diff, sd_diff, std_error, df) = if opts.paired {
        if n1 != n2 {
            return Err(StatsError::Unpaired {
                baseline: n1,
                candidate: n2,
            });
        }
        let d: Vec<f64> = baseline.iter().zip(candidate).map(|(b, c)| b - c).collect();
        let sd_d = sd(&d);
        let n = n1 as f64;
        (n, mean(&d), sd_d, sd_d / n.sqrt(), n - 1.0)
    } else {
        let (a, b) = (n1 as f64, n2 as f64);
        let pooled = (((a - 1.0) * s1 * s1 + (b - 1.0) * s2 * s2) / (a + b - 2.0)).sqrt();
        let harmonic = if n1 == n2 {
            a
        } else {
            2.0 / (1.0 / a + 1.0 / b)
        };
        let se = pooled * (1.0 / a + 1.0 / b).sqrt();
        (harmonic, m1 - m2, pooled, se, a + b - 2.0)
    };
    // Differences that agree to rounding (common random numbers with additive noise) have a
    // spread of a few ulps, not a real one: treat it as zero instead of dividing by it.
    let scale = baseline
        .iter()
        .chain(candidate)
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let (sd_diff, std_error) = if sd_diff <= 1e-12 * scale {
        (0.0, 0.0)
    } else {
        (sd_diff, std_error)
    };
    let test = Test {
        mean_diff,
        std_error,
        df,
        dist: opts.dist,
        alpha: opts.alpha,
    };
    let critical = test.critical();
    let cohens_d = finite(mean_diff / ((s1 * s1 + s2 * s2) / 2.0).sqrt());
    let hedges_g = cohens_d.map(|d| d * (1.0 - 3.0 / (4.0 * (n1 + n2) as f64 - 9.0)));
    Ok(Comparison {
        paired: opts.paired,
        dist: opts.dist,
        alpha: opts.alpha,
        beta: opts.beta,
        delta: opts.delta,
        n,
        n_baseline: n1,
        n_candidate: n2,
        mean_baseline: m1,
        sd_baseline: s1,
        mean_candidate: m2,
        sd_candidate: s2,
        mean_diff,
        sd_diff,
        std_error,
        df,
        statistic: test.statistic(),
        critical,
        cutoff: critical * std_error,
        p_value: test.p_value(),
        decision: test.decision(),
        power: opts.delta.map(|d| test.power_at(d)),
        cohens_d,
        hedges_g,
        severity: opts.delta.map(|d| test.severity_at(d)),
        sample_size: opts
            .delta
            .and_then(|d| finite(sample_size(opts.alpha, opts.beta, sd_diff, d))),
    })
}

impl Comparison {
    /// The parts the severity and power curves are drawn from.
    pub fn test(&self) -> Test {
        Test {
            mean_diff: self.mean_diff,
            std_error: self.std_error,
            df: self.df,
            dist: self.dist,
            alpha: self.alpha,
        }
    }

    /// One sentence on what the decision's severity says, for Table 11.3.
    pub fn severity_statement(&self) -> String {
        let Some((delta, sev)) = self.delta.zip(self.severity) else {
            return format!(
                "{} ({}); no relevant difference Δ given, so no severity at Δ",
                self.decision.label(),
                p_clause(self.p_value)
            );
        };
        match self.decision {
            Decision::Reject => format!(
                "H0 rejected; the claim \"the candidate improves on the baseline by more than \
                 Δ = {}\" passes with severity {:.3}",
                fmt_g(delta),
                sev
            ),
            Decision::FailToReject => format!(
                "H0 not rejected; the claim \"the improvement is at most Δ = {}\" passes with \
                 severity {:.3}",
                fmt_g(delta),
                sev
            ),
        }
    }

    /// The statistics as aligned text lines.
    pub fn to_text(&self) -> String {
        let opt = |v: Option<f64>| v.map(fmt_g).unwrap_or_else(|| "–".to_string());
        let mut rows: Vec<(String, String)> = vec![
            (
                "samples".into(),
                format!(
                    "{} (baseline n = {}, candidate n = {})",
                    if self.paired { "paired" } else { "unpaired" },
                    self.n_baseline,
                    self.n_candidate
                ),
            ),
            (
                "baseline mean (sd)".into(),
                format!(
                    "{} ({})",
                    fmt_g(self.mean_baseline),
                    fmt_g(self.sd_baseline)
                ),
            ),
            (
                "candidate mean (sd)".into(),
                format!(
                    "{} ({})",
                    fmt_g(self.mean_candidate),
                    fmt_g(self.sd_candidate)
                ),
            ),
            (
                "mean difference x̄".into(),
                format!(
                    "{} (baseline − candidate; > 0 favours the candidate)",
                    fmt_g(self.mean_diff)
                ),
            ),
            (
                if self.paired {
                    "sd of differences s_d"
                } else {
                    "pooled sd s_p"
                }
                .into(),
                fmt_g(self.sd_diff),
            ),
            ("n".into(), fmt_g(self.n)),
            ("standard error".into(), fmt_g(self.std_error)),
            (
                "test".into(),
                match self.dist {
                    Dist::Z => "one-sided z test of H0: μ ≤ 0 vs H1: μ > 0".to_string(),
                    Dist::T => format!(
                        "one-sided t test (df = {}) of H0: μ ≤ 0 vs H1: μ > 0",
                        fmt_g(self.df)
                    ),
                },
            ),
            ("statistic".into(), fmt_g(self.statistic)),
            ("alpha".into(), fmt_g(self.alpha)),
            ("cut-off c".into(), fmt_g(self.cutoff)),
            ("p-value".into(), fmt_p(self.p_value)),
            ("decision".into(), self.decision.label().to_string()),
            ("Δ".into(), opt(self.delta)),
            ("power at Δ".into(), opt(self.power)),
            ("Cohen's d".into(), opt(self.cohens_d)),
            ("Hedges' g".into(), opt(self.hedges_g)),
            ("severity at Δ".into(), opt(self.severity)),
        ];
        rows.push((
            format!("sample size (β = {})", fmt_g(self.beta)),
            self.sample_size
                .map(|n| format!("{} → {} per algorithm", fmt_g(n), n.ceil()))
                .unwrap_or_else(|| "–".to_string()),
        ));
        let w = rows
            .iter()
            .map(|(k, _)| k.chars().count())
            .max()
            .unwrap_or(0);
        let mut out = String::new();
        for (k, v) in rows {
            let pad = w - k.chars().count();
            out.push_str(&format!("{k}{}  {v}\n", " ".repeat(pad)));
        }
        out.push_str(&self.severity_statement());
        out.push('\n');
        out
    }
}

/// A number with 4 significant digits, switching to exponent form for very large or small
/// magnitudes; trailing zeros trimmed.
pub fn fmt_g(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        let s = format!("{v:.3e}");
        // 1.230e-5 → 1.23e-5
        if let Some((m, e)) = s.split_once('e') {
            let m = if m.contains('.') {
                m.trim_end_matches('0').trim_end_matches('.')
            } else {
                m
            };
            return format!("{m}e{e}");
        }
        return s;
    }
    let digits = (3 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// "p = 0.0123" or "p < 1e-16".
pub fn p_clause(p: f64) -> String {
    let f = fmt_p(p);
    if f.starts_with('<') {
        format!("p {f}")
    } else {
        format!("p = {f}")
    }
}

/// A p-value: 4 significant digits, "< 1e-16" below double precision's resolution.
pub fn fmt_p(p: f64) -> String {
    if p < 1e-16 {
        "< 1e-16".to_string()
    } else {
        fmt_g(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_of_the_mean_integrates_to_one_and_peaks_at_mu() {
        for dist in [Dist::Z, Dist::T] {
            let t = Test {
                mean_diff: 3.0,
                std_error: 2.0,
                df: 4.0,
                dist,
                alpha: 0.05,
            };
            // Trapezoid rule over ±60 se.
            let (a, b, n) = (-120.0, 130.0, 20_000);
            let h = (b - a) / n as f64;
            let area: f64 = (0..=n)
                .map(|i| {
                    let w = if i == 0 || i == n { 0.5 } else { 1.0 };
                    w * t.density_at(a + h * i as f64, 5.0)
                })
                .sum::<f64>()
                * h;
            assert!((area - 1.0).abs() < 2e-3, "{dist:?}: {area}");
            assert!(t.density_at(5.0, 5.0) > t.density_at(5.5, 5.0));
            assert!(t.density_at(5.0, 5.0) > t.density_at(4.5, 5.0));
        }
        let flat = Test {
            mean_diff: 1.0,
            std_error: 0.0,
            df: 4.0,
            dist: Dist::T,
            alpha: 0.05,
        };
        assert_eq!(flat.density_at(1.0, 0.0), 0.0);
    }

    /// Mayo (2018), p. 345, as in SPOT's own test of `spotSeverity`: x̄ = 90, n = 200,
    /// σ = 450, unpaired (se = σ·√2/√n = 45), α = 0.025, z.
    #[test]
    fn mayo_severity_values() {
        let t = Test {
            mean_diff: 90.0,
            std_error: 450.0 * 2f64.sqrt() / 200f64.sqrt(),
            df: 398.0,
            dist: Dist::Z,
            alpha: 0.025,
        };
        assert!(t.decision().rejected());
        for (mu, want) in [(200.0, 0.007253771), (100.0, 0.4120704), (50.0, 0.8129686)] {
            let got = t.severity_at(mu);
            assert!((got - want).abs() < 1e-7, "mu {mu}: {got} vs {want}");
        }
    }

    #[test]
    fn noncentral_t_reduces_to_central_and_is_monotone() {
        let t = StudentsT::new(0.0, 1.0, 7.0).unwrap();
        for x in [-3.0, -0.5, 0.0, 0.7, 2.5] {
            assert!((noncentral_t_cdf(x, 7.0, 0.0) - t.cdf(x)).abs() < 1e-12);
        }
        let mut last = 0.0;
        for i in -40..=40 {
            let v = noncentral_t_cdf(i as f64 / 4.0, 9.0, 1.5);
            assert!(v >= last - 1e-14);
            last = v;
        }
    }

    #[test]
    fn degenerate_and_invalid_inputs() {
        let o = Options {
            delta: Some(1.0),
            ..Options::default()
        };
        let c = compare(&[2.0, 2.0, 2.0], &[1.0, 1.0, 1.0], &o).unwrap();
        assert_eq!(c.sd_diff, 0.0);
        // Identical values whose mean is inexact have no spread either.
        let same = [24.129964413622268; 3]; // sum / 3 is not exactly 24.129964413622268
        assert_ne!(same.iter().sum::<f64>() / 3.0, same[0]);
        assert_eq!(sd(&same), 0.0);
        // Equal differences up to rounding count as no spread.
        let b = [20.4, 8.0, -2.8];
        let c2 = compare(&b, &[0.3, -12.1, -22.9], &o).unwrap();
        assert_eq!(c2.sd_diff, 0.0);
        assert_eq!(c2.std_error, 0.0);
        assert!(c.decision.rejected());
        assert_eq!(c.p_value, 0.0);
        assert_eq!(c.cohens_d, None);
        assert!(compare(&[1.0], &[1.0], &o).is_err());
        assert!(compare(&[1.0, 2.0], &[1.0, 2.0, 3.0], &o).is_err());
        assert!(compare(&[1.0, f64::NAN], &[1.0, 2.0], &o).is_err());
        let bad = Options { alpha: 1.5, ..o };
        assert!(compare(&[1.0, 2.0], &[1.0, 2.0], &bad).is_err());
    }

    #[test]
    fn number_formatting() {
        assert_eq!(fmt_g(0.0123456), "0.01235");
        assert_eq!(fmt_g(123.456), "123.5");
        assert_eq!(fmt_g(2.0), "2");
        assert_eq!(fmt_g(1.5e-5), "1.5e-5");
        assert_eq!(fmt_p(1e-20), "< 1e-16");
    }
}
