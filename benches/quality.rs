//! Quality benchmark of the whole SPOT loop, against Optuna GP's figures re-measured by
//! `benches/baselines/optuna_reference.py`:
//!
//! - Branin, 50 evaluations, initial design 10, seeds 1–10;
//! - Hartmann-6, 100 evaluations, initial design 20, seeds 1–10;
//! - 6-D Rosenbrock + N(0, 1) noise, 300 evaluations, 30 initial points × 5 replicates,
//!   5 replicates per infill point (60 distinct points), seeds 1–5 (the baseline used 1–3).
//!
//! Measured (2-core AVX-512 machine, 10 seeds; Rosenbrock 5), median / worst:
//! Branin spot 0.398234 / 0.399102, refined 0.397898 / 0.397977 (Optuna GP 0.39792 / 0.39808);
//! Hartmann-6 spot −3.202800 / −3.199148 (4 of 10 seeds in the global basin, 6 in the −3.2032
//! one), refined −3.322304 / −3.319957 (10 of 10; seeds 11–20: −3.322263 / −3.308202, 10 of
//! 10) (Optuna GP −3.32231 / −3.31985 on 5 seeds; re-run here on 10,
//! `baselines/optuna_reference.out.txt`: −3.32229 / −2.86855, 7 of 10); Rosenbrock spot
//! 27.89 / 50.06, refined 23.94 / 48.55 (Optuna GP 0.61 / 1.03 with 300 distinct points; with
//! 60 points of 5-replicate means, as here, re-run: median 26.2; `model.escape` never
//! triggers there, the noise keeps EI above the threshold).
//!
//! `default` (a spec naming only the space, the budget and with noise the replicates, compiled
//! under the default profile), same machine, loaded: Branin 0.397898 / 0.397977, Hartmann-6
//! −3.322304 / −3.319957 (10 of 10 global; the profile's values equal `refined` here, and so
//! do the figures), Rosenbrock 21.80 / 36.49 (design 20 × 5 instead of 30 × 5, still 60
//! distinct points). With the default profile's warm fits and compressed tail (2-core AMD
//! EPYC, AVX2, a CI build beside it): Branin 0.397890 / 0.397906, Hartmann-6 −3.322326 /
//! −3.321240 (10 of 10 global; the same figures as the suite's, which runs the same specs).
//! With the GP as the default's model without noise (its end game at a 1e-10 jitter, a search
//! of 200 · dim; same EPYC, idle): Branin 0.397888 / 0.397890, Hartmann-6 −3.322264 /
//! −3.201023 (9 of 10 global; seeds 11–20: −3.322319 / −3.322117, 10 of 10); the Rosenbrock
//! case has noise and keeps Kriging. With the GP's vectorized exponentials and K⁻¹ from L⁻¹
//! (fits a rounding apart; same EPYC, idle): Branin 0.397888 / 0.397890, Hartmann-6 seeds
//! 1–10 −3.322235 / −3.137670, 11–20 −3.322161 / −3.136023, 21–30 −3.322279 / −3.137674
//! (26 of 30 global). With the variance by products with Z = L⁻¹ (a rounding apart again;
//! same EPYC class, AVX2): Branin 0.397887 / 0.397890, Hartmann-6 seeds 1–10 −3.322300 /
//! −3.321538, 11–20 −3.322137 / −3.190897, 21–30 −3.322317 / −3.076900 (27 of 30 global).
//! With the GP's second search at 100 · dim and its polish at 50 · dim (same EPYC class, AVX2):
//! Hartmann-6 seeds 1–30 26 of 30 global (seeds 11, 13, 14, 22 in local basins, −3.0734 to
//! −3.1377); the noisy Rosenbrock's Kriging searches 200 · dim now (docs/engine.md).
//!
//! Each problem runs in two configurations (and `default`, below): `spot`, SPOT's settings (as the baselines ran the
//! SPOT ports), and `refined`, the same plus the refinements SPOT lacks: a Nelder–Mead polish
//! of every surrogate search (`optimizer.polish = 100·k`), converged basins set aside
//! (`model.escape = 1e-3`), the last evaluations on the predicted minimum
//! (`model.exploit_last`: 8 without noise, 2 points × 5 replicates with), and without noise a
//! tiny fitted nugget (`lambda` in [1e-10, 1e-6]) instead of none, which keeps Ψ conditioned
//! when proposals cluster (with `use_lambda = false` the rcond penalty then forces short
//! length scales and the model degrades late in a run). The escape and exploit settings were
//! picked from a handful tried on Hartmann-6 seeds 1–20; on seeds 21–30, not looked at before
//! (`QUALITY_FIRST_SEED=21`), refined gives −3.322177 / −3.321396 (10 of 10 global), spot
//! −3.318554 / −3.202188 (6 of 10).
//!
//! The score of a run is the noise-free value at the recommended point: the best evaluation
//! without noise, the best configuration by mean over its replicates with noise (D7).
//! Run with `cargo bench --bench quality`; `QUALITY_SEEDS=N` caps the seeds per problem,
//! `QUALITY_ONLY=branin|hartmann6|rosenbrock` runs one problem, `QUALITY_CONFIG=spot|refined|default`
//! one configuration. `default` compiles a spec that names only the space, the budget and (with
//! noise) the replicates, so the `default` profile chooses every other control.

use spotlang::engine::{self, Options};
use spotlang::objective::functions;
use spotlang::plan::{Plan, Target};
use std::time::Instant;

struct Problem {
    name: &'static str,
    plan: Plan,
    /// The problem as a spec that names no profile and no refinement (only the space, the
    /// budget and, with noise, the replicates): what the `default` configuration compiles.
    spec: String,
    seeds: u64,
    truth: fn(&[f64]) -> f64,
    /// Best tool of the baseline table: (tool, median, worst).
    baseline: (&'static str, f64, f64),
    optimum: f64,
}

fn branin_truth(x: &[f64]) -> f64 {
    functions::branin(x[0], x[1])
}

fn hartmann_truth(x: &[f64]) -> f64 {
    let x: [f64; 6] = x.try_into().expect("Hartmann-6 points have 6 coordinates");
    functions::hartmann6(&x)
}

fn problems() -> Vec<Problem> {
    let mut branin = engine::box_plan("branin", &[-5.0, 0.0], &[10.0, 15.0], 50);
    branin.control.design.size = 10;
    // SPOT's buildKriging default for a deterministic objective (Chapter 11 turns it off
    // for the noisy DDPG runs).
    branin.control.model.reinterpolate = true;
    // 2000·k surrogate evaluations per search, 5× the Chapter 11 setting: the search is
    // cheap next to the likelihood fit and sharpens the final digits (measured: Branin
    // median 0.39807 vs 0.39858 at 400·k, Hartmann-6 4 vs 1 of 10 seeds in the global basin).
    branin.control.optimizer.fun_evals = 2000 * 2;
    engine::refresh_budget(&mut branin);

    let mut hartmann = engine::box_plan("hartmann6", &[0.0; 6], &[1.0; 6], 100);
    hartmann.control.design.size = 20;
    hartmann.control.model.reinterpolate = true;
    hartmann.control.optimizer.fun_evals = 2000 * 6;
    engine::refresh_budget(&mut hartmann);

    // Bounds are not stated by the baseline; [-2, 2]^6 is assumed (a common Rosenbrock box).
    let mut rosen = engine::box_plan("rosenbrock_noisy", &[-2.0; 6], &[2.0; 6], 300);
    rosen.control.noise = true;
    rosen.control.replicates = 5;
    rosen.control.design.size = 30;
    rosen.control.design.replicates = 5;
    engine::refresh_budget(&mut rosen);

    vec![
        Problem {
            name: "branin",
            plan: branin,
            spec: plain_spec("branin", &[(-5.0, 10.0), (0.0, 15.0)], "fun_evals = 50"),
            seeds: 10,
            truth: branin_truth,
            baseline: ("Optuna GP", 0.39792, 0.39808),
            optimum: functions::BRANIN_MIN,
        },
        Problem {
            name: "hartmann6",
            plan: hartmann,
            spec: plain_spec("hartmann6", &[(0.0, 1.0); 6], "fun_evals = 100"),
            seeds: 10,
            truth: hartmann_truth,
            baseline: ("Optuna GP", -3.32231, -3.31985),
            optimum: functions::HARTMANN6_MIN,
        },
        Problem {
            name: "rosenbrock",
            plan: rosen,
            // 5 replicates of every point, the design's too: 60 distinct points, as `spot`.
            spec: plain_spec(
                "rosenbrock_noisy",
                &[(-2.0, 2.0); 6],
                "fun_evals = 300\nnoise = true\nreplicates = 5\ndesign = { replicates = 5 }",
            ),
            seeds: 5,
            truth: functions::rosenbrock,
            baseline: ("Optuna GP", 0.61, 1.03),
            optimum: 0.0,
        },
    ]
}

/// A TOML spec of `objective` over the box `bounds` (variables x1…xk) with the `[control]`
/// lines `control`, naming no profile.
fn plain_spec(objective: &str, bounds: &[(f64, f64)], control: &str) -> String {
    let mut s = format!("[experiment]\nname = \"{objective}\"\nobjective = \"{objective}\"\n");
    for (i, (lo, hi)) in bounds.iter().enumerate() {
        s += &format!(
            "\n[tunevars.x{}]\ntype = \"numeric\"\nlower = {lo:?}\nupper = {hi:?}\n",
            i + 1
        );
    }
    if objective.ends_with("_noisy") {
        s += "\n[fixvars]\nnoise_sd = 1.0\n";
    }
    s + "\n[control]\n" + control + "\n"
}

/// The `default` configuration: the problem's plain spec compiled, so the default profile
/// fills in every control.
fn compiled(spec: &str) -> Plan {
    let out = spotlang::frontend::compile_str(spec, spotlang::syntax::Format::Toml);
    assert!(
        !out.has_errors(),
        "the bench spec compiles: {:?}",
        out.diags
    );
    let plan = out.plan.expect("a plan");
    assert_eq!(plan.control.profile, spotlang::plan::Profile::Default);
    plan
}

/// The `refined` configuration (module docs).
fn refined(plan: &mut Plan) {
    plan.control.optimizer.polish = 100 * plan.dim();
    plan.control.model.escape = 1e-3;
    if plan.control.noise {
        plan.control.model.exploit_last = 2 * plan.control.replicates;
    } else {
        plan.control.model.exploit_last = 8;
        plan.control.model.use_lambda = true;
        plan.control.model.log10_lambda = (-10.0, -6.0);
    }
}

/// Optional overrides from the environment, applied to every problem, for trying settings:
/// `QUALITY_RESTARTS`, `QUALITY_INFILL_EVALS` (per dimension), `QUALITY_TARGET` (y|s|ei),
/// `QUALITY_MLE_BUDGET` (likelihood evaluations per hyperparameter), `QUALITY_LAMBDA`
/// (true|false), `QUALITY_LAMBDA_RANGE` (`a,b`: log10 λ bounds), `QUALITY_REINTERPOLATE`
/// (true|false), `QUALITY_POLISH` (Nelder–Mead evaluations per dimension), `QUALITY_EXPLOIT`
/// (`model.exploit_last`), `QUALITY_ESCAPE` (`model.escape`), `QUALITY_UNIFORM` (set: a
/// uniform random initial design), `QUALITY_FIRST_SEED` (default 1: seeds N, N+1, …, to
/// check a setting on seeds it was not chosen on).
fn overrides(plan: &mut Plan) {
    let get = |k: &str| std::env::var(k).ok();
    if let Some(r) = get("QUALITY_RESTARTS").and_then(|v| v.parse().ok()) {
        plan.control.optimizer.restarts = r;
    }
    if let Some(e) = get("QUALITY_INFILL_EVALS").and_then(|v| v.parse::<usize>().ok()) {
        plan.control.optimizer.fun_evals = e * plan.dim();
    }
    match get("QUALITY_TARGET").as_deref() {
        Some("y") => plan.control.model.target = Target::Y,
        Some("s") => plan.control.model.target = Target::S,
        Some("ei") => plan.control.model.target = Target::Ei,
        _ => {}
    }
    if let Some(b) = get("QUALITY_MLE_BUDGET").and_then(|v| v.parse().ok()) {
        plan.control.model.budget_per_parameter = b;
    }
    if let Some(b) = get("QUALITY_LAMBDA").and_then(|v| v.parse().ok()) {
        plan.control.model.use_lambda = b;
    }
    if let Some(e) = get("QUALITY_POLISH").and_then(|v| v.parse::<usize>().ok()) {
        plan.control.optimizer.polish = e * plan.dim();
    }
    if let Some((a, b)) = get("QUALITY_LAMBDA_RANGE").and_then(|v| {
        let (a, b) = v.split_once(',')?;
        Some((a.parse().ok()?, b.parse().ok()?))
    }) {
        plan.control.model.log10_lambda = (a, b);
    }
    if let Some(e) = get("QUALITY_EXPLOIT").and_then(|v| v.parse().ok()) {
        plan.control.model.exploit_last = e;
    }
    if let Some(e) = get("QUALITY_ESCAPE").and_then(|v| v.parse().ok()) {
        plan.control.model.escape = e;
    }
    if get("QUALITY_UNIFORM").is_some() {
        plan.control.design.kind = spotlang::plan::DesignKind::Uniform;
    }
    if let Some(b) = get("QUALITY_REINTERPOLATE").and_then(|v| v.parse().ok()) {
        plan.control.model.reinterpolate = b;
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

fn main() {
    let cap: Option<u64> = std::env::var("QUALITY_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok());
    let only = std::env::var("QUALITY_ONLY").ok();
    let config = std::env::var("QUALITY_CONFIG").ok();
    println!("spotlang quality benchmark (noise-free value at the recommended point)");
    for (p, name) in problems().into_iter().flat_map(|p| {
        let mut r = Problem {
            plan: p.plan.clone(),
            spec: p.spec.clone(),
            ..p
        };
        refined(&mut r.plan);
        let d = Problem {
            plan: compiled(&p.spec),
            spec: p.spec.clone(),
            ..p
        };
        [(p, "spot"), (r, "refined"), (d, "default")]
    }) {
        if only.as_deref().is_some_and(|o| o != p.name)
            || config.as_deref().is_some_and(|c| c != name)
        {
            continue;
        }
        let objective = functions::build(&p.plan.experiment.objective).expect("built-in");
        let seeds = cap.map_or(p.seeds, |c| c.min(p.seeds));
        let first = std::env::var("QUALITY_FIRST_SEED")
            .ok()
            .and_then(|s| s.parse::<u64>().ok())
            .unwrap_or(1);
        let mut scores = Vec::new();
        let mut walls = Vec::new();
        for seed in first..first + seeds {
            let mut plan = p.plan.clone();
            overrides(&mut plan);
            plan.control.seed_spot = seed;
            plan.control.seed_fun = seed;
            let dir = tempfile::tempdir().expect("temporary folder");
            engine::run_dir::prepare(dir.path(), &plan, None).expect("fresh run folder");
            let t0 = Instant::now();
            let out = engine::tune(&plan, dir.path(), objective.as_ref(), Options::default())
                .expect("tuning runs");
            let wall = t0.elapsed().as_secs_f64();
            let x = if plan.control.noise {
                out.best_mean.map(|b| b.x)
            } else {
                out.best.map(|b| b.0)
            }
            .expect("some evaluation succeeded");
            let score = (p.truth)(&x);
            println!(
                "  {:<10} {name:<7} seed {seed:>2}: {score:>12.6}  ({} evals, {wall:.2} s)",
                p.name, out.evaluations
            );
            scores.push(score);
            walls.push(wall);
        }
        let worst = scores.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let med = median(&mut scores);
        let wall_med = median(&mut walls);
        let (tool, bm, bw) = p.baseline;
        println!(
            "{:<10} {name:<7} median {med:.6}  worst {worst:.6}  (optimum {:.6}; {tool}: \
             median {bm}, worst {bw}); wall median {wall_med:.2} s per run, {} seeds",
            p.name, p.optimum, seeds
        );
    }
}
