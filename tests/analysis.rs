//! Validation (best vs. default) and the comparison statistics against scipy.

use crate::run_folder::{self, Toy};
use crate::support::close;
use spotlang::analysis::best::{best_by_mean, best_single, configurations};
use spotlang::analysis::stats::{self, Dist, Options};
use spotlang::analysis::validate;
use spotlang::journal::{self, Phase, Status};
use spotlang::value::Value;

fn fixture() -> serde_json::Value {
    let text = include_str!("fixtures/stats/stats.json");
    serde_json::from_str(text).expect("the fixture is valid JSON")
}

#[test]
fn compare_agrees_with_scipy_on_every_fixture() {
    let fx = fixture();
    let cases = fx["cases"].as_array().expect("cases");
    assert!(cases.len() >= 10);
    for c in cases {
        let name = c["name"].as_str().expect("name");
        let nums = |k: &str| -> Vec<f64> {
            c[k].as_array()
                .expect("array")
                .iter()
                .map(|v| v.as_f64().expect("number"))
                .collect()
        };
        let opts = Options {
            alpha: c["alpha"].as_f64().expect("alpha"),
            beta: c["beta"].as_f64().expect("beta"),
            delta: c["delta"].as_f64(),
            dist: if c["dist"] == "t" { Dist::T } else { Dist::Z },
            paired: c["paired"].as_bool().expect("paired"),
        };
        let got = stats::compare(&nums("baseline"), &nums("candidate"), &opts)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let json = serde_json::to_value(&got).expect("serializes");
        let want = &c["expect"];
        for key in [
            "mean_diff",
            "sd_diff",
            "std_error",
            "statistic",
            "critical",
            "cutoff",
            "p_value",
            "power",
            "cohens_d",
            "hedges_g",
            "severity",
            "sample_size",
        ] {
            let w = want[key].as_f64().expect("expected number");
            let g = json[key]
                .as_f64()
                .unwrap_or_else(|| panic!("{name}: {key} missing"));
            // p-values and powers near 0 are compared absolutely.
            if w.abs() < 1e-6 {
                assert!((g - w).abs() < 1e-12, "{name} {key}: {g} vs {w}");
            } else {
                close(g, w, 1e-8, &format!("{name} {key}"));
            }
        }
        assert_eq!(json["decision"], want["decision"], "{name}");
        assert!(json["n"].is_number(), "{name}: n");
    }
}

#[test]
fn noncentral_t_agrees_with_scipy() {
    let fx = fixture();
    for p in fx["noncentral_t"].as_array().expect("grid") {
        let f = |k: &str| p[k].as_f64().expect("number");
        let got = stats::noncentral_t_cdf(f("x"), f("df"), f("ncp"));
        assert!(
            (got - f("cdf")).abs() < 1e-10,
            "nct({}, {}) at {}: {got} vs {}",
            f("df"),
            f("ncp"),
            f("x"),
            f("cdf")
        );
    }
}

#[test]
fn best_single_and_best_by_mean() {
    let plan = run_folder::plan(true);
    let records = run_folder::tune_records(&plan);
    let configs = configurations(&records);
    // 4 design points + one new sequential point + one more; the re-proposed point is merged.
    assert_eq!(configs.len(), 6);
    let reproposed = configs
        .iter()
        .find(|c| c.x[0] == 1.0)
        .expect("configuration 2");
    assert_eq!(reproposed.evals, vec![1, 5, 10]);
    let sigmoid = &configs[0];
    assert_eq!((sigmoid.ys.len(), sigmoid.n_failed), (1, 1));

    let single = best_single(&records).expect("some success");
    let min = records
        .iter()
        .filter_map(|r| r.y)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(single.y, min);

    let best = best_by_mean(&records, &plan.control).expect("some success");
    // The means by hand, over the complete configurations: the last one (x1 = 1.9) got one of
    // its two replicates before the budget ended, so it ranks after them, though its single
    // value is the smallest mean of all.
    let mean_of = |x0: f64| {
        let ys: Vec<f64> = records
            .iter()
            .filter(|r| r.x[0] == x0)
            .filter_map(|r| r.y)
            .collect();
        ys.iter().sum::<f64>() / ys.len() as f64
    };
    let expected = [1.0, 6.0, 2.2]
        .into_iter()
        .min_by(|a, b| mean_of(*a).total_cmp(&mean_of(*b)))
        .expect("non-empty");
    assert_eq!(best.x[0], expected);
    assert!(
        mean_of(1.9) < mean_of(expected),
        "the short configuration's mean is smaller"
    );
    close(best.mean, mean_of(expected), 1e-15, "best mean");
    assert_eq!(best.n_failed, 0);
}

#[test]
fn validation_runs_pairs_seeds_and_resumes() {
    let plan = run_folder::plan(true);
    let tune = run_folder::tune_records(&plan);
    let dir = tempfile::tempdir().expect("tempdir");
    run_folder::write(dir.path(), &plan, &tune);
    validate(&plan, dir.path(), &Toy, 3).expect("validation runs");

    let path = dir.path().join("journal.jsonl");
    let all = journal::read(&path).expect("journal");
    let val: Vec<_> = all.iter().filter(|r| r.phase == Phase::Validate).collect();
    assert_eq!(val.len(), 12);
    let best = best_by_mean(&tune, &plan.control).expect("best");
    let default_x = plan.default_x().expect("defaults");
    for (i, r) in val.iter().enumerate() {
        assert_eq!(r.eval, i);
        assert_eq!(r.iteration, 0);
        assert_eq!(r.seed, 13 + (i / 2) as u64, "common random numbers");
        let (config, x) = if i % 2 == 0 {
            ("tuned", &best.x)
        } else {
            ("default", &default_x)
        };
        assert_eq!(r.config.as_deref(), Some(config));
        assert_eq!(&r.x, x);
        assert_eq!(r.params["episodes"], Value::Int(100), "validation override");
        assert_eq!(r.status, Status::Ok);
    }
    // Each record's value is what the objective gives for its own params and seed.
    for r in &val {
        let y = spotlang::objective::Objective::evaluate(&Toy, &r.params, r.seed)
            .expect("ok")
            .y;
        assert_eq!(r.y, Some(y));
    }

    // Resume: cut the journal after the tuning records and three validation records.
    let text = std::fs::read_to_string(&path).expect("journal");
    let keep: Vec<&str> = text.lines().take(tune.len() + 3).collect();
    let dir2 = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir2.path().join("journal.jsonl"), keep.join("\n") + "\n").expect("write");
    validate(&plan, dir2.path(), &Toy, 1).expect("resumes");
    let resumed = journal::read(&dir2.path().join("journal.jsonl")).expect("journal");
    let strip = |v: &[journal::Record]| {
        v.iter()
            .map(|r| (r.phase, r.eval, r.seed, r.x.clone(), r.y, r.config.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(strip(&resumed), strip(&all));
    // A finished validation runs nothing more.
    validate(&plan, dir2.path(), &Toy, 1).expect("no-op");
    assert_eq!(
        journal::read(&dir2.path().join("journal.jsonl"))
            .expect("journal")
            .len(),
        all.len()
    );
}

#[test]
fn validation_refuses_missing_defaults_and_foreign_records() {
    let mut plan = run_folder::plan(true);
    let tune = run_folder::tune_records(&plan);
    let dir = tempfile::tempdir().expect("tempdir");
    run_folder::write(dir.path(), &plan, &tune);
    validate(&plan, dir.path(), &Toy, 1).expect("runs");
    // The same journal under another seed_start: records do not belong.
    plan.validation.as_mut().expect("block").seed_start = 99;
    let err = validate(&plan, dir.path(), &Toy, 1).expect_err("foreign records");
    assert!(err.to_string().contains("does not belong"), "{err}");

    let mut plan = run_folder::plan(true);
    plan.dimensions[1].default = None;
    let dir = tempfile::tempdir().expect("tempdir");
    run_folder::write(dir.path(), &plan, &tune);
    let err = validate(&plan, dir.path(), &Toy, 1).expect_err("no default");
    assert!(err.to_string().contains("lr has no default"), "{err}");

    // No validation block: nothing to do, nothing written.
    let plan = run_folder::plan(false);
    let dir = tempfile::tempdir().expect("tempdir");
    run_folder::write(dir.path(), &plan, &tune);
    validate(&plan, dir.path(), &Toy, 1).expect("no-op");
    assert_eq!(
        journal::read(&dir.path().join("journal.jsonl"))
            .expect("journal")
            .len(),
        tune.len()
    );
}

/// A validation run on a part of the tuning journal (an interrupted run), then tuning goes on
/// and finds another best: the validation redoes the tuned arm for the new best (the old
/// records are left aside, not refused), keeps the default arm, and the samples are the new
/// best's.
#[test]
fn validation_follows_a_new_best_after_resume() {
    let plan = run_folder::plan(true);
    let tune = run_folder::tune_records(&plan);
    let full_best = best_by_mean(&tune, &plan.control).expect("best");
    // The prefix whose best by mean differs from the full journal's.
    let cut = (1..tune.len())
        .rev()
        .find(|&n| best_by_mean(&tune[..n], &plan.control).is_some_and(|b| b.x != full_best.x))
        .expect("some prefix has another best");
    let dir = tempfile::tempdir().expect("tempdir");
    run_folder::write(dir.path(), &plan, &tune[..cut]);
    let first = validate(&plan, dir.path(), &Toy, 1).expect("validates the best so far");
    assert_eq!(first.superseded, 0);
    assert_eq!(first.ran, 12);
    // Tuning resumed: the rest of the tuning records are appended.
    let path = dir.path().join("journal.jsonl");
    let mut w = journal::Writer::open(&path).expect("journal");
    for r in &tune[cut..] {
        w.append(r).expect("append");
    }
    drop(w);
    let second = validate(&plan, dir.path(), &Toy, 1).expect("redoes the tuned arm");
    assert_eq!(second.superseded, 6, "the old best's 6 tuned records");
    assert_eq!(second.ran, 6, "only the tuned arm runs again");
    let arms = second.arms.expect("arms");
    assert_eq!(arms.tuned.x, full_best.x);
    let records = journal::read(&path).expect("journal");
    let samples = spotlang::analysis::validation::Samples::from_records(&records, &plan.control);
    assert_eq!(samples.tuned_done, 6);
    assert_eq!(samples.default_done, 6);
    // The samples are the new best's values, seed by seed.
    let v = plan.validation.as_ref().expect("block");
    for (i, y) in samples.tuned.iter().enumerate() {
        let params = plan.params(&full_best.x, Some(&v.fixed)).expect("params");
        let want = spotlang::objective::Objective::evaluate(&Toy, &params, v.seed_start + i as u64)
            .expect("ok")
            .y;
        assert_eq!(*y, Some(want), "replicate {i}");
    }
    // A third run has nothing left to do.
    let third = validate(&plan, dir.path(), &Toy, 1).expect("no-op");
    assert_eq!(third.ran, 0);
}

/// An objective for the fill test: the tuning batch's task (seed 1000) waits, up to 20 s,
/// until the validation's default evaluations have run on the slot it leaves idle.
struct WaitsForFill {
    others: std::sync::atomic::AtomicUsize,
    want: usize,
}

impl spotlang::objective::Objective for WaitsForFill {
    fn evaluate(
        &self,
        p: &spotlang::value::Params,
        seed: u64,
    ) -> Result<spotlang::objective::Evaluation, spotlang::objective::EvalError> {
        use std::sync::atomic::Ordering;
        if seed == 1000 {
            let t = std::time::Instant::now();
            while self.others.load(Ordering::SeqCst) < self.want && t.elapsed().as_secs() < 20 {
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
        } else {
            self.others.fetch_add(1, Ordering::SeqCst);
        }
        spotlang::objective::Objective::evaluate(&Toy, p, seed)
    }
}

#[test]
fn default_evaluations_run_on_idle_slots_give_the_same_validation_records() {
    use spotlang::analysis::validation::{default_fill, validate_filled};
    use spotlang::exec::{self, Task};
    let plan = run_folder::plan(true);
    let replicates = plan
        .validation
        .as_ref()
        .expect("a validation block")
        .replicates;
    let tune = run_folder::tune_records(&plan);
    let records_of = |dir: &std::path::Path| {
        let mut v: Vec<_> = journal::read(&dir.join("journal.jsonl"))
            .expect("journal")
            .into_iter()
            .filter(|r| r.phase == Phase::Validate)
            .collect();
        for r in &mut v {
            r.seconds = 0.0;
        }
        v
    };
    let plain = tempfile::tempdir().expect("tempdir");
    run_folder::write(plain.path(), &plan, &tune);
    let s = validate(&plan, plain.path(), &Toy, 1).expect("validation runs");
    assert_eq!((s.ran, s.early), (2 * replicates, 0));

    let filled = tempfile::tempdir().expect("tempdir");
    run_folder::write(filled.path(), &plan, &tune);
    let fill = default_fill(&plan, filled.path()).expect("the defaults' evaluations are fixed");
    assert_eq!(fill.waiting(), replicates);
    // A tuning batch of one task on two workers: the idle one runs the fill meanwhile.
    let obj = WaitsForFill {
        others: std::sync::atomic::AtomicUsize::new(0),
        want: replicates,
    };
    let batch = [Task {
        params: plan.params(&tune[0].x, None).expect("params"),
        seed: 1000,
    }];
    let out = exec::evaluate_all_filled(&obj, &batch, 2, Some(&fill), |_, _| true);
    assert!(out[0].as_ref().is_some_and(|o| o.result.is_ok()));
    assert_eq!(
        fill.waiting(),
        0,
        "every default evaluation ran on the idle slot"
    );
    let s = validate_filled(
        &plan,
        filled.path(),
        &Toy,
        2,
        &mut |_, _, _| {},
        Some(&fill),
    )
    .expect("validation runs");
    assert_eq!((s.ran, s.early), (2 * replicates, replicates));
    assert_eq!(records_of(filled.path()), records_of(plain.path()));
    // Resumed: a finished validation has nothing left to fill.
    assert!(default_fill(&plan, filled.path()).is_none());
}

/// Every "best by mean" a user sees names one configuration: the engine's outcome (from its
/// archive), `report.txt` (which `spotlang run` prints as its summary), `summary.json` and the
/// validation's tuned arm, also when the configuration with the smallest mean failed on a seed.
#[test]
fn every_best_by_mean_agrees_when_a_configuration_failed_on_some_seeds() {
    let plan = run_folder::plan(true);
    let mut records = run_folder::tune_records(&plan);
    // The optimum x1 = 2 with `act = sigmoid`: a small value on seed 1, a failure on seed 2.
    let flattering = [2.0, -2.5, -1.2, 90.0, 3.0];
    for seed in [1, 2] {
        let mut r = records.last().expect("records").clone();
        r.eval = records.len();
        r.iteration += 1;
        r.x = flattering.to_vec();
        r.params = plan.params(&flattering, None).expect("five coordinates");
        r.seed = seed;
        let out = spotlang::objective::Objective::evaluate(&Toy, &r.params, seed);
        r.y = out.as_ref().ok().map(|e| e.y);
        r.status = if out.is_ok() {
            Status::Ok
        } else {
            Status::Failed
        };
        r.error = out.err().map(|e| e.to_string());
        records.push(r);
    }
    let configs = configurations(&records);
    let failing = configs.iter().find(|c| c.x == flattering).expect("added");
    assert_eq!((failing.ys.len(), failing.n_failed), (1, 1));
    let best = best_by_mean(&records, &plan.control).expect("some success");
    assert_ne!(best.x, flattering.to_vec());
    assert_eq!(best.n_failed, 0);
    // The case is a real one: by its mean alone the failing configuration would win.
    assert!(failing.mean().expect("one success") < best.mean);

    // The engine ranks its archive by the same rule.
    let mut archive = spotlang::engine::Archive::default();
    for r in &records {
        archive.push(r.x.clone(), r.y);
    }
    // The design's 4 points × 2 replicates are the first 8 rows.
    let engine_best = archive
        .best_complete_mean(8, &plan.control)
        .expect("some success");
    assert_eq!(engine_best.x, best.x);
    assert_eq!((engine_best.n, engine_best.mean), (best.n, best.mean));

    // The report and summary.json, then the validation's tuned arm.
    let dir = tempfile::tempdir().expect("tempdir");
    run_folder::write(dir.path(), &plan, &records);
    spotlang::report::write_all(dir.path()).expect("report");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("summary.json")).expect("summary.json"),
    )
    .expect("JSON");
    let x_tuning: Vec<f64> = summary["best_mean"]["x_tuning"]
        .as_array()
        .expect("best_mean.x_tuning")
        .iter()
        .map(|v| v.as_f64().expect("a number"))
        .collect();
    assert_eq!(x_tuning, best.x);
    let report = std::fs::read_to_string(dir.path().join("report.txt")).expect("report.txt");
    let line = format!(
        "Best configuration by mean: mean = {}, sd = {}, n = {}\n",
        stats::fmt_g(best.mean),
        best.sd.map_or("–".to_string(), stats::fmt_g),
        best.n
    );
    assert!(report.contains(&line), "{line:?} not in\n{report}");
    let session = validate(&plan, dir.path(), &Toy, 1).expect("validation runs");
    assert_eq!(session.arms.expect("a validation block").tuned.x, best.x);
}
