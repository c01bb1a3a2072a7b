//! The numerical core against its references: Kriging vs the numpy transcription of SPOT's
//! formulas (`tests/fixtures/kriging/make_fixtures.py` → `kriging.json`), robustness of the
//! fit, DE on standard test functions, and the maximin LHD.

use crate::support::close;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::Value as Json;
use spotlang::objective::functions::{self, rosenbrock};
use spotlang::optim::{self, DeConfig};
use spotlang::plan::{Target, VarType};
use spotlang::surrogate::{Kriging, KrigingConfig, ei};

fn fixture() -> Json {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/kriging/kriging.json"
    );
    let text = std::fs::read_to_string(path).expect("fixture committed with the tests");
    serde_json::from_str(&text).expect("fixture is JSON")
}

fn f64s(v: &Json) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|e| e.as_f64().expect("number"))
        .collect()
}

fn rows(v: &Json) -> Vec<Vec<f64>> {
    v.as_array().expect("array").iter().map(f64s).collect()
}

fn types(v: &Json) -> Vec<VarType> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|t| match t.as_str() {
            Some("factor") => VarType::Factor,
            Some("integer") => VarType::Integer,
            _ => VarType::Numeric,
        })
        .collect()
}

fn config(c: &Json, reinterpolate: bool) -> KrigingConfig {
    let mut cfg = KrigingConfig::spot(types(&c["types"]));
    cfg.use_lambda = c["use_lambda"].as_bool().expect("bool");
    cfg.reinterpolate = reinterpolate;
    cfg
}

#[test]
fn likelihood_and_predictions_match_the_numpy_transcription() {
    let fx = fixture();
    for c in fx["cases"].as_array().expect("cases") {
        let name = c["name"].as_str().expect("name");
        let x = rows(&c["x"]);
        let y = f64s(&c["y"]);
        let lt = f64s(&c["log10_theta"]);
        let ll = c["log10_lambda"].as_f64().expect("number");
        let cfg = config(c, false);
        let mut params = lt.clone();
        if cfg.use_lambda {
            params.push(ll);
        }
        let nll = Kriging::neg_ln_like_at(&x, &y, &cfg, &params).expect("valid data");
        let want = c["neg_ln_like"].as_f64().expect("number");
        if c.get("mu").is_none() {
            // The rcond penalty: penval − log10(rcond). R's rcond is LAPACK dgecon on an LU
            // factor, ours the same 1-norm estimator on Cholesky solves; at rcond ~ 1e-14 the
            // inverse itself is only good to κ·ε ~ 1e-2, so log10(rcond) agrees to ~0.01.
            let penval = c["penval"].as_f64().expect("number");
            assert!(
                want > penval + 10.0,
                "{name}: the fixture must exercise the penalty"
            );
            assert!((nll - want).abs() < 0.05, "{name}: {nll} vs {want}");
            continue;
        }
        close(nll, want, 1e-9, &format!("{name} NegLnLike"));
        for reinterp in [false, true] {
            let cfg = config(c, reinterp);
            let m = Kriging::with_hyperparameters(&x, &y, &cfg, &lt, ll).expect("valid data");
            assert!(m.guard().is_none(), "{name}: {:?}", m.guard());
            close(
                m.mu(),
                c["mu"].as_f64().expect("mu"),
                1e-9,
                &format!("{name} mu"),
            );
            close(
                m.sigma2(),
                c["sigma2"].as_f64().expect("s2"),
                1e-9,
                &format!("{name} sigma2"),
            );
            close(
                m.neg_ln_like(),
                want,
                1e-9,
                &format!("{name} NegLnLike of the model"),
            );
            close(
                m.best_mean(),
                c["best_mean"].as_f64().expect("m"),
                1e-12,
                &format!("{name} min"),
            );
            // EI as spotlang computes it: SPOT's closed form, in log space below z = −5 (D11).
            let (sd_key, ei_key) = if reinterp {
                ("sd_ri", "ei_ri_d11")
            } else {
                ("sd", "ei_d11")
            };
            if reinterp {
                let s2 = m.sigma2_reinterpolated().expect("re-interpolating model");
                close(
                    s2,
                    c["sigma2_ri"].as_f64().expect("s2ri"),
                    1e-9,
                    &format!("{name} sigma2_ri"),
                );
            }
            let sigma2 = m.sigma2_reinterpolated().unwrap_or(m.sigma2());
            let xn = rows(&c["x_new"]);
            let means = f64s(&c["mean"]);
            let sds = f64s(&c[sd_key]);
            let eis = f64s(&c[ei_key]);
            for (i, p) in xn.iter().enumerate() {
                let pr = m.predict(p);
                let what = format!("{name} point {i} reinterpolate={reinterp}");
                close(pr.mean, means[i], 1e-9, &format!("{what} mean"));
                // The variance s² = σ̂²(… − ψᵀΨ⁻¹ψ) is a difference of O(σ̂²) terms, and
                // ψᵀΨ⁻¹ψ is only as accurate as Ψ (resp. Ψ_B) is conditioned, on either side:
                // so the tolerance is 1e-9 relative plus σ̂²·n·ε/rcond. (Ψ_B after the pseudo-
                // inverse's truncation has a condition number of at most 1/√ε.) Where Ψ is well
                // conditioned that is 1e-9 relative; at sample points under re-interpolation
                // the reference's exact 0 is matched to round-off.
                let n = x.len() as f64;
                let rc = if !reinterp {
                    c["rcond"].as_f64().expect("rcond")
                } else if c["psib_route"] == "ginv" {
                    f64::EPSILON.sqrt()
                } else {
                    c["psib_rcond"].as_f64().expect("rcond of Psi_B")
                };
                let (v, vref) = (pr.sd * pr.sd, sds[i] * sds[i]);
                let tol = 1e-9 * vref + sigma2 * n * f64::EPSILON / rc;
                assert!(
                    (v - vref).abs() <= tol,
                    "{what} variance: {v} vs {vref}, tolerance {tol:e}"
                );
                let ei = m.infill(Target::Ei, p);
                if tol <= 2e-9 * vref {
                    close(pr.sd, sds[i], 1e-9, &format!("{what} sd"));
                    close(ei, eis[i], 1e-9, &format!("{what} ei"));
                } else {
                    let sd_tol = tol / (pr.sd + sds[i]).max(1e-300);
                    assert!(
                        (pr.sd - sds[i]).abs() <= sd_tol.min(tol.sqrt()) * 1.01,
                        "{what} sd: {} vs {}",
                        pr.sd,
                        sds[i]
                    );
                    let z = (m.best_mean() - means[i]) / sds[i];
                    if z < ei::TAIL_Z {
                        // In the tail −log10 EI ≈ (z²/2 + 2 ln|z|)/ln 10, so a relative error
                        // δ of s moves it by about (z² + 2)·δ/ln 10: the conditioning error of s
                        // is magnified. Check the formula on the reference's own (mean, s), and
                        // the value within that propagated error.
                        close(
                            ei::neg_log10_ei(means[i], sds[i], m.best_mean()),
                            eis[i],
                            1e-9,
                            &format!("{what} tail ei"),
                        );
                        let delta = (pr.sd - sds[i]).abs() / sds[i];
                        let tol = 1e-9 * eis[i] + (z * z + 2.0) * delta / std::f64::consts::LN_10;
                        assert!(
                            (ei - eis[i]).abs() <= tol * 1.01,
                            "{what} tail ei: {ei} vs {}, tolerance {tol:e}",
                            eis[i]
                        );
                    } else {
                        assert!(
                            (ei - eis[i]).abs() < 1e-6 * eis[i].abs().max(1.0),
                            "{what} ei: {ei} vs {}",
                            eis[i]
                        );
                    }
                }
                assert_eq!(m.infill(Target::Y, p), pr.mean);
                assert_eq!(m.infill(Target::S, p), -pr.sd);
            }
        }
    }
}

fn branin(x: &[f64]) -> f64 {
    functions::branin(x[0], x[1])
}

fn branin_data(n: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let x = spotlang::design::lhd(
        &mut rng,
        &[-5.0, 0.0],
        &[10.0, 15.0],
        &[VarType::Numeric; 2],
        n,
        10,
        &[],
    );
    let y = x.iter().map(|p| branin(p)).collect();
    (x, y)
}

#[test]
fn fit_finds_a_likelihood_no_worse_than_fixed_guesses_and_predicts_well() {
    let (x, y) = branin_data(30, 1);
    let mut cfg = KrigingConfig::spot(vec![VarType::Numeric; 2]);
    cfg.reinterpolate = false;
    let m = Kriging::fit(&x, &y, &cfg, &mut ChaCha8Rng::seed_from_u64(2)).expect("fit");
    assert_eq!(
        m.evaluations(),
        30 * 20,
        "SPOT's budget: NP = 30, 19 generations"
    );
    for guess in [[0.0, 0.0, -3.0], [-1.0, -1.0, -6.0], [1.0, 0.5, -2.0]] {
        let g = Kriging::neg_ln_like_at(&x, &y, &cfg, &guess).expect("valid");
        assert!(
            m.neg_ln_like() <= g,
            "fit {} vs guess {guess:?} {g}",
            m.neg_ln_like()
        );
    }
    // Out-of-sample error on a 20×20 grid, relative to the spread of Branin there.
    let mut se = 0.0;
    let mut var = 0.0;
    let grid: Vec<Vec<f64>> = (0..400)
        .map(|i| {
            vec![
                -5.0 + 15.0 * (i % 20) as f64 / 19.0,
                15.0 * (i / 20) as f64 / 19.0,
            ]
        })
        .collect();
    let truth: Vec<f64> = grid.iter().map(|p| branin(p)).collect();
    let mean_t = truth.iter().sum::<f64>() / 400.0;
    for (p, t) in grid.iter().zip(&truth) {
        se += (m.predict(p).mean - t).powi(2);
        var += (t - mean_t).powi(2);
    }
    assert!(se / var < 0.05, "relative MSE {}", se / var);
    // Batch prediction is the same as one by one.
    let many = m.predict_many(&grid);
    for (p, q) in grid.iter().zip(&many) {
        assert_eq!(m.predict(p), *q);
    }
}

#[test]
fn parallel_and_sequential_fits_are_bit_identical() {
    let (x, y) = branin_data(60, 3);
    let cfg = KrigingConfig::spot(vec![VarType::Numeric; 2]);
    let a = Kriging::fit_with(&x, &y, &cfg, &mut ChaCha8Rng::seed_from_u64(5), Some(false))
        .expect("fit");
    let b = Kriging::fit_with(&x, &y, &cfg, &mut ChaCha8Rng::seed_from_u64(5), Some(true))
        .expect("fit");
    assert_eq!(a.log10_theta(), b.log10_theta());
    assert_eq!(a.log10_lambda(), b.log10_lambda());
    assert_eq!(a.neg_ln_like().to_bits(), b.neg_ln_like().to_bits());
    let p = [1.234, 5.678];
    assert_eq!(a.predict(&p), b.predict(&p));
}

fn assert_usable(m: &Kriging, probes: &[Vec<f64>]) {
    for p in probes {
        let pr = m.predict(p);
        assert!(
            pr.mean.is_finite() && pr.sd.is_finite() && pr.sd >= 0.0,
            "{pr:?} at {p:?}"
        );
        for t in [Target::Y, Target::S, Target::Ei] {
            assert!(m.infill(t, p).is_finite(), "{t:?} at {p:?}");
        }
    }
}

#[test]
fn robust_to_duplicates_constant_y_tiny_data_and_no_nugget() {
    let probes = vec![
        vec![0.0, 0.0],
        vec![0.5, 0.25],
        vec![1.0, 1.0],
        vec![7.0, -3.0],
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for reinterpolate in [false, true] {
        for use_lambda in [true, false] {
            let mut cfg = KrigingConfig::spot(vec![VarType::Numeric; 2]);
            cfg.reinterpolate = reinterpolate;
            cfg.use_lambda = use_lambda;
            cfg.budget_per_parameter = 50;
            // Duplicate rows with different y (noise), no nugget: Ψ is singular.
            let x = vec![
                vec![0.0, 0.0],
                vec![1.0, 1.0],
                vec![0.0, 0.0],
                vec![0.5, 0.2],
                vec![1.0, 1.0],
            ];
            let y = vec![1.0, 2.0, 1.5, 0.3, 2.2];
            let m = Kriging::fit(&x, &y, &cfg, &mut rng).expect("fit");
            assert_usable(&m, &probes);
            assert_eq!(m.best_mean(), 0.3);
            if !use_lambda {
                assert!(m.guard().is_some(), "a singular Ψ needs the guard");
                assert!(m.lambda() > 0.0);
            }
            // Constant y.
            let x: Vec<Vec<f64>> = (0..6).map(|i| vec![i as f64, (i * i) as f64]).collect();
            let m = Kriging::fit(&x, &[4.0; 6], &cfg, &mut rng).expect("fit");
            assert_usable(&m, &probes);
            assert!((m.predict(&[2.5, 3.0]).mean - 4.0).abs() < 1e-9);
            // n = 1 and n = 2.
            let m = Kriging::fit(&[vec![0.3, 0.7]], &[2.0], &cfg, &mut rng).expect("fit");
            assert_usable(&m, &probes);
            assert!((m.predict(&[0.3, 0.7]).mean - 2.0).abs() < 1e-9);
            let m = Kriging::fit(
                &[vec![0.3, 0.7], vec![0.9, 0.1]],
                &[2.0, -1.0],
                &cfg,
                &mut rng,
            )
            .expect("fit");
            assert_usable(&m, &probes);
            // Ill-conditioned: 40 points packed into a 1e-7 box plus one far away.
            let mut x: Vec<Vec<f64>> = (0..40)
                .map(|i| {
                    vec![
                        1e-7 * (i as f64 / 40.0),
                        1e-7 * ((i * 7 % 40) as f64 / 40.0),
                    ]
                })
                .collect();
            x.push(vec![1.0, 1.0]);
            let y: Vec<f64> = x.iter().map(|p| p[0] + p[1]).collect();
            let m = Kriging::fit(&x, &y, &cfg, &mut rng).expect("fit");
            assert_usable(&m, &probes);
        }
    }
}

#[test]
fn fit_rejects_malformed_data_without_panicking() {
    let cfg = KrigingConfig::spot(vec![VarType::Numeric; 2]);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    assert!(Kriging::fit(&[], &[], &cfg, &mut rng).is_err());
    assert!(Kriging::fit(&[vec![0.0, 1.0]], &[1.0, 2.0], &cfg, &mut rng).is_err());
    assert!(Kriging::fit(&[vec![0.0, 1.0], vec![0.0]], &[1.0, 2.0], &cfg, &mut rng).is_err());
    assert!(
        Kriging::fit(
            &[vec![0.0, 1.0], vec![1.0, 0.0]],
            &[1.0, f64::NAN],
            &cfg,
            &mut rng
        )
        .is_err()
    );
}

#[test]
fn predict_rounds_integer_and_factor_inputs_half_to_even() {
    let x: Vec<Vec<f64>> = (0..8)
        .map(|i| vec![(i % 4 + 1) as f64, (i / 4 + 1) as f64, i as f64 / 7.0])
        .collect();
    let y: Vec<f64> = x.iter().map(|p| p[0] * p[0] - p[1] + p[2]).collect();
    let cfg = KrigingConfig::spot(vec![VarType::Integer, VarType::Factor, VarType::Numeric]);
    let m = Kriging::fit(&x, &y, &cfg, &mut ChaCha8Rng::seed_from_u64(4)).expect("fit");
    assert_eq!(m.predict(&[2.5, 1.0, 0.3]), m.predict(&[2.0, 1.0, 0.3]));
    assert_eq!(m.predict(&[3.5, 1.5, 0.3]), m.predict(&[4.0, 2.0, 0.3]));
    assert_ne!(m.predict(&[2.0, 1.0, 0.3]), m.predict(&[3.0, 1.0, 0.3]));
}

fn rastrigin(x: &[f64]) -> f64 {
    10.0 * x.len() as f64
        + x.iter()
            .map(|v| v * v - 10.0 * (2.0 * std::f64::consts::PI * v).cos())
            .sum::<f64>()
}

/// DE with SPOT's settings (NP = 10·d, F 0.8, CR 0.5) and a budget of 5,000·d² evaluations,
/// 5 seeds per dimension. Rosenbrock: every run reaches the optimum (f < 1e-4, x within 0.05
/// of 1). Rastrigin: the median run reaches the global optimum in 2 and 5 dimensions; in 10
/// dimensions DEoptim's greedy local-to-best strategy typically stalls one or two unit steps
/// away (f ≈ 0.995 or 1.99, the nearest local optima; a random point has f ≈ 180), so there
/// the median must be below 2.5.
#[test]
fn de_reaches_the_optimum_of_rosenbrock_and_rastrigin() {
    for d in [2usize, 5, 10] {
        let budget = 5000 * d * d;
        let cfg = DeConfig::spot(d, budget);
        let mut rastrigin_values = Vec::new();
        for seed in 0..5u64 {
            let r = optim::de(
                &mut |x: &[f64]| rosenbrock(x),
                &vec![-5.0; d],
                &vec![10.0; d],
                &cfg,
                &mut ChaCha8Rng::seed_from_u64(seed),
            );
            assert!(
                r.y < 1e-4,
                "Rosenbrock d={d} seed {seed}: {} after {} evaluations",
                r.y,
                r.evaluations
            );
            assert!(
                r.x.iter().all(|v| (v - 1.0).abs() < 0.05),
                "Rosenbrock d={d}: {:?}",
                r.x
            );
            let r = optim::de(
                &mut |x: &[f64]| rastrigin(x),
                &vec![-5.12; d],
                &vec![5.12; d],
                &cfg,
                &mut ChaCha8Rng::seed_from_u64(100 + seed),
            );
            rastrigin_values.push(r.y);
        }
        rastrigin_values.sort_by(f64::total_cmp);
        let median = rastrigin_values[2];
        let bound = if d <= 5 { 1e-4 } else { 2.5 };
        assert!(median < bound, "Rastrigin d={d}: {rastrigin_values:?}");
    }
}

/// SPOT's documented contrast (predictKrigingReinterpolation's example): with a nugget, the
/// regression variance stays of order σ̂²λ at the sample points, while re-interpolation
/// brings the error estimate there close to zero; away from the data both are positive.
#[test]
fn reinterpolation_removes_the_error_at_sample_points() {
    let (x, y) = branin_data(20, 7);
    let noisy: Vec<f64> = y
        .iter()
        .enumerate()
        .map(|(i, v)| v + if i % 2 == 0 { 0.5 } else { -0.5 })
        .collect();
    let mut cfg = KrigingConfig::spot(vec![VarType::Numeric; 2]);
    cfg.reinterpolate = false;
    let reg = Kriging::with_hyperparameters(&x, &noisy, &cfg, &[0.5, 0.3], -2.0).expect("fit");
    cfg.reinterpolate = true;
    let ri = Kriging::with_hyperparameters(&x, &noisy, &cfg, &[0.5, 0.3], -2.0).expect("fit");
    let s_reg: f64 = x.iter().map(|p| reg.predict(p).sd).sum::<f64>() / 20.0;
    let s_ri: f64 = x.iter().map(|p| ri.predict(p).sd).sum::<f64>() / 20.0;
    assert!(
        s_reg > 10.0 * s_ri,
        "regression {s_reg} vs re-interpolated {s_ri}"
    );
    assert!(s_reg > 0.1 * (reg.sigma2() * reg.lambda()).sqrt());
    let far = [2.5, 7.5];
    assert!(reg.predict(&far).sd > 0.0 && ri.predict(&far).sd > 0.0);
    // Both use the same mean.
    assert_eq!(reg.predict(&far).mean, ri.predict(&far).mean);
}
