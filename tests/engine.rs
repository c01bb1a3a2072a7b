//! The SPOT loop: budget, seeds, duplicates, failures, resume, parallel jobs, batches.
//!
//! Plans are built in code ([`spotlang::engine::box_plan`]), so these tests need no spec
//! front end. Budgets are small and the surrogate searches short, to keep the suite fast.

use spotlang::engine::{self, Options, Prepared, RunDirError, RunStatus, State, Termination};
use spotlang::journal::{self, Phase, Record, Status};
use spotlang::objective::{EvalError, Evaluation, Objective, functions};
use spotlang::plan::{Plan, VarType};
use spotlang::value::Params;
use std::path::Path;

/// A small, fast plan: short MLE and infill searches.
fn small(objective: &str, lower: &[f64], upper: &[f64], fun_evals: usize) -> Plan {
    let mut p = engine::box_plan(objective, lower, upper, fun_evals);
    p.control.design.size = 6;
    p.control.model.budget_per_parameter = 40;
    p.control.optimizer.fun_evals = 300;
    engine::refresh_budget(&mut p);
    p
}

/// A noisy plan over a tiny integer grid, so the surrogate search re-proposes points.
fn noisy_grid(fun_evals: usize, replicates: usize) -> Plan {
    let mut p = small("sphere_noisy", &[-1.0, -1.0], &[1.0, 1.0], fun_evals);
    for d in &mut p.dimensions {
        d.var_type = VarType::Integer;
    }
    p.control.noise = true;
    p.control.replicates = replicates;
    p.control.design.size = 3;
    p.control.design.replicates = 2;
    p.control.seed_fun = 11;
    engine::refresh_budget(&mut p);
    p
}

fn run(plan: &Plan, dir: &Path, objective: &dyn Objective, opts: Options) -> engine::Outcome {
    assert!(engine::run_dir::prepare(dir, plan, None).is_ok());
    engine::tune(plan, dir, objective, opts).expect("tuning runs")
}

fn builtin(plan: &Plan) -> Box<dyn Objective> {
    functions::build(&plan.experiment.objective).expect("built-in objective")
}

/// The tune records sorted by eval, `seconds` zeroed (the one field that may differ).
fn journal_of(dir: &Path) -> Vec<Record> {
    let mut v: Vec<Record> = journal::read(&dir.join("journal.jsonl"))
        .expect("journal reads")
        .into_iter()
        .filter(|r| r.phase == Phase::Tune)
        .collect();
    for r in &mut v {
        r.seconds = 0.0;
    }
    v
}

fn opts_jobs(jobs: usize) -> Options {
    Options {
        jobs,
        ..Options::default()
    }
}

/// Runs `plan` into a fresh folder stopped after each count of `stops` in turn (each a killed
/// session), then resumed to the end with `jobs` workers: the last outcome and the folder's
/// journal.
fn kill_and_resume(
    plan: &Plan,
    f: &dyn Objective,
    stops: &[usize],
    jobs: usize,
) -> (engine::Outcome, Vec<Record>) {
    let dir = tempfile::tempdir().unwrap();
    for &n in stops {
        let opts = Options {
            stop_after: Some(n),
            ..Options::default()
        };
        run(plan, dir.path(), f, opts);
    }
    let out = run(plan, dir.path(), f, opts_jobs(jobs));
    (out, journal_of(dir.path()))
}

/// The journal of `plan` with one worker, checked to be its journal with two workers and
/// after the kills at `stops` (resumed with two), and to share exactly its first `shared`
/// records with the journal of `other` (the plan with one setting changed) and differ after.
fn reproducible_and_apart(
    plan: &Plan,
    f: &dyn Objective,
    other: &Plan,
    shared: usize,
    stops: &[usize],
) -> Vec<Record> {
    let (a, b, c) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    run(plan, a.path(), f, opts_jobs(1));
    run(plan, b.path(), f, opts_jobs(2));
    run(other, c.path(), f, opts_jobs(1));
    let want = journal_of(a.path());
    assert_eq!(want.len(), plan.control.fun_evals);
    assert_eq!(want, journal_of(b.path()));
    let apart = journal_of(c.path());
    assert_eq!(want[..shared], apart[..shared]);
    assert_ne!(want, apart);
    let (out, resumed) = kill_and_resume(plan, f, stops, 2);
    assert!(out.replayed > 0);
    assert_eq!(resumed, want);
    want
}

#[test]
fn budget_is_spent_exactly_and_never_exceeded() {
    for (fun_evals, replicates, batch) in [(17, 3, 1), (20, 4, 2), (13, 5, 1), (9, 2, 3)] {
        let mut plan = noisy_grid(fun_evals, replicates);
        plan.control.batch = batch;
        let dir = tempfile::tempdir().unwrap();
        let out = run(
            &plan,
            dir.path(),
            builtin(&plan).as_ref(),
            Options::default(),
        );
        assert_eq!(out.evaluations, fun_evals);
        assert_eq!(out.termination, Some(Termination::Budget));
        let j = journal_of(dir.path());
        assert_eq!(
            j.iter().map(|r| r.eval).collect::<Vec<_>>(),
            (0..fun_evals).collect::<Vec<_>>()
        );
    }
}

#[test]
fn seeds_follow_the_replicate_count_in_the_tuning_scale() {
    let plan = noisy_grid(40, 3);
    let dir = tempfile::tempdir().unwrap();
    run(
        &plan,
        dir.path(),
        builtin(&plan).as_ref(),
        Options::default(),
    );
    let j = journal_of(dir.path());
    // Initial design: 3 points stacked twice, block r gets seed_fun + r − 1.
    let design: Vec<&Record> = j.iter().filter(|r| r.iteration == 0).collect();
    assert_eq!(design.len(), 6);
    for (i, r) in design.iter().enumerate() {
        assert_eq!(r.x, design[i % 3].x);
    }
    // Every evaluation: seed_fun + the number of earlier evaluations of the same point.
    let mut re_proposed = 0;
    for (i, r) in j.iter().enumerate() {
        let earlier = j[..i].iter().filter(|q| q.x == r.x).count() as u64;
        assert_eq!(r.seed, 11 + earlier, "eval {i}");
    }
    // Per iteration: a new point gets `replicates` evaluations (unless the budget ends), a
    // re-proposed one exactly one.
    let last_iter = j.last().unwrap().iteration;
    for it in 1..=last_iter {
        let rows: Vec<&Record> = j.iter().filter(|r| r.iteration == it).collect();
        let first = rows[0].eval;
        let seen_before = j[..first].iter().any(|q| q.x == rows[0].x);
        assert!(rows.iter().all(|r| r.x == rows[0].x));
        if seen_before {
            re_proposed += 1;
            assert_eq!(rows.len(), 1, "iteration {it}");
        } else if it < last_iter {
            assert_eq!(rows.len(), 3, "iteration {it}");
        }
    }
    // A 3 × 3 grid is exhausted quickly: re-proposals must have happened.
    assert!(re_proposed > 0);
}

#[test]
fn without_noise_duplicates_are_replaced_and_every_seed_is_seed_fun() {
    let mut plan = small("sphere", &[-2.0, -2.0], &[2.0, 2.0], 20);
    for d in &mut plan.dimensions {
        d.var_type = VarType::Integer;
    }
    plan.control.seed_fun = 5;
    let dir = tempfile::tempdir().unwrap();
    run(
        &plan,
        dir.path(),
        builtin(&plan).as_ref(),
        Options::default(),
    );
    let j = journal_of(dir.path());
    assert_eq!(j.len(), 20);
    for (i, r) in j.iter().enumerate() {
        assert_eq!(r.seed, 5);
        // Integer coordinates are rounded before anything else (D3).
        assert!(
            r.x.iter()
                .all(|v| v.fract() == 0.0 && (-2.0..=2.0).contains(v))
        );
        // Design points can coincide after rounding; infill points never repeat (D9).
        if r.iteration > 0 {
            assert!(j[..i].iter().all(|q| q.x != r.x), "eval {i} repeats");
        }
    }
}

/// Values of `sphere` except: panics for x1 > 1.5, NaN for x1 < −1.5, an error for x2 > 1.5.
struct Flaky;
impl Objective for Flaky {
    fn evaluate(&self, p: &Params, _seed: u64) -> Result<Evaluation, EvalError> {
        let x1 = p["x1"].as_f64().unwrap_or(0.0);
        let x2 = p["x2"].as_f64().unwrap_or(0.0);
        if x1 > 1.5 {
            panic!("flaky objective at x1 = {x1}");
        }
        if x1 < -1.5 {
            return Ok(Evaluation::value(f64::NAN));
        }
        if x2 > 1.5 {
            return Err(EvalError::Failed("refused".into()));
        }
        Ok(Evaluation::value(x1 * x1 + x2 * x2))
    }
}

#[test]
fn failures_are_journalled_and_the_run_goes_on() {
    let mut plan = small("flaky", &[-2.0, -2.0], &[2.0, 2.0], 30);
    plan.control.design.size = 12;
    engine::refresh_budget(&mut plan);
    let dir = tempfile::tempdir().unwrap();
    let out = run(&plan, dir.path(), &Flaky, Options::default());
    assert_eq!(out.evaluations, 30);
    let j = journal_of(dir.path());
    let failed: Vec<&Record> = j.iter().filter(|r| r.status == Status::Failed).collect();
    assert!(
        !failed.is_empty(),
        "a 12-point LHD on [-2,2]² hits the failing regions"
    );
    for r in &failed {
        assert_eq!(r.y, None);
        let e = r.error.as_deref().unwrap_or("");
        assert!(
            e.contains("panicked") || e.contains("non-finite") || e.contains("refused"),
            "{e}"
        );
    }
    for r in j.iter().filter(|r| r.status == Status::Ok) {
        assert!(r.y.is_some_and(f64::is_finite));
    }
    // The best is a successful evaluation.
    let (_, best) = out.best.expect("some evaluation succeeded");
    assert!(j.iter().any(|r| r.y == Some(best)));
}

#[test]
fn jobs_do_not_change_the_journal() {
    for plan in [
        noisy_grid(30, 3),
        small("branin", &[-5.0, 0.0], &[10.0, 15.0], 16),
    ] {
        let a = tempfile::tempdir().unwrap();
        let b = tempfile::tempdir().unwrap();
        run(&plan, a.path(), builtin(&plan).as_ref(), opts_jobs(1));
        run(&plan, b.path(), builtin(&plan).as_ref(), opts_jobs(2));
        assert_eq!(journal_of(a.path()), journal_of(b.path()));
    }
}

#[test]
fn a_killed_run_resumes_to_the_uninterrupted_result() {
    let plan = noisy_grid(30, 3);
    let f = builtin(&plan);
    let full = tempfile::tempdir().unwrap();
    let reference = run(&plan, full.path(), f.as_ref(), Options::default());
    let want = journal_of(full.path());
    for (stops, jobs) in [(vec![1usize], 1usize), (vec![4, 5, 9], 1), (vec![7, 3], 2)] {
        let dir = tempfile::tempdir().unwrap();
        for n in stops {
            let opts = Options {
                jobs,
                stop_after: Some(n),
                ..Options::default()
            };
            let out = run(&plan, dir.path(), f.as_ref(), opts);
            assert_eq!(out.termination, None);
            let st = State::read(dir.path()).unwrap().unwrap();
            assert_eq!(st.status, RunStatus::Interrupted);
            assert!(journal_of(dir.path()).len() < want.len());
        }
        let out = run(&plan, dir.path(), f.as_ref(), opts_jobs(jobs));
        assert!(out.replayed > 0);
        assert_eq!(journal_of(dir.path()), want);
        assert_eq!(out.best, reference.best);
        assert_eq!(out.best_mean, reference.best_mean);
    }
}

#[test]
fn a_truncated_or_torn_journal_resumes_to_the_same_result() {
    let plan = small("branin", &[-5.0, 0.0], &[10.0, 15.0], 14);
    let f = builtin(&plan);
    let full = tempfile::tempdir().unwrap();
    run(&plan, full.path(), f.as_ref(), Options::default());
    let want = journal_of(full.path());
    let text = std::fs::read_to_string(full.path().join("journal.jsonl")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    for keep in [0, 3, 6, 7, 11, 13] {
        let dir = tempfile::tempdir().unwrap();
        engine::run_dir::prepare(dir.path(), &plan, None).unwrap();
        let mut cut = lines[..keep].join("\n");
        if keep > 0 {
            cut.push('\n');
        }
        // A kill in the middle of writing the next line.
        cut.push_str(&lines[keep][..lines[keep].len() / 2]);
        std::fs::write(dir.path().join("journal.jsonl"), cut).unwrap();
        let out = engine::tune(&plan, dir.path(), f.as_ref(), Options::default()).unwrap();
        assert_eq!(out.replayed, keep);
        assert_eq!(journal_of(dir.path()), want, "kept {keep} lines");
    }
}

#[test]
fn rerunning_a_finished_run_evaluates_nothing() {
    let plan = small("sphere", &[-1.0, -1.0], &[1.0, 1.0], 10);
    let dir = tempfile::tempdir().unwrap();
    let a = run(
        &plan,
        dir.path(),
        builtin(&plan).as_ref(),
        Options::default(),
    );
    let b = run(
        &plan,
        dir.path(),
        builtin(&plan).as_ref(),
        Options::default(),
    );
    assert_eq!(b.replayed, 10);
    assert_eq!(a.best, b.best);
    assert_eq!(journal_of(dir.path()).len(), 10);
}

#[test]
fn a_changed_plan_is_refused_with_what_changed() {
    let plan = small("sphere", &[-1.0, -1.0], &[1.0, 1.0], 10);
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(
        engine::run_dir::prepare(dir.path(), &plan, Some(("x = 1\n", "toml"))).unwrap(),
        Prepared::Fresh
    );
    assert!(dir.path().join("spec.toml").exists());
    assert!(dir.path().join("plan.json").exists());
    assert!(dir.path().join("logs").is_dir());
    // The number of jobs is not part of the experiment.
    let mut jobs = plan.clone();
    jobs.control.jobs = Some(4);
    assert_eq!(
        engine::run_dir::prepare(dir.path(), &jobs, None).unwrap(),
        Prepared::Resumed
    );
    let mut changed = plan.clone();
    changed.control.fun_evals = 12;
    changed.dimensions[1].upper = 2.0;
    match engine::run_dir::prepare(dir.path(), &changed, None) {
        Err(RunDirError::Changed { differences, .. }) => {
            assert_eq!(
                differences,
                vec![
                    "control.fun_evals: 10 → 12".to_string(),
                    "dimensions[1].upper: 1.0 → 2.0".to_string()
                ]
            );
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    let msg = engine::run_dir::prepare(dir.path(), &changed, None)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("control.fun_evals"), "{msg}");
}

#[test]
fn batches_propose_several_distinct_points_deterministically() {
    let mut plan = small("branin", &[-5.0, 0.0], &[10.0, 15.0], 18);
    plan.control.batch = 3;
    engine::refresh_budget(&mut plan);
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    run(&plan, a.path(), builtin(&plan).as_ref(), opts_jobs(1));
    run(&plan, b.path(), builtin(&plan).as_ref(), opts_jobs(3));
    let j = journal_of(a.path());
    assert_eq!(j, journal_of(b.path()));
    for it in 1..=4 {
        let rows: Vec<&Record> = j.iter().filter(|r| r.iteration == it).collect();
        assert_eq!(rows.len(), 3, "iteration {it}");
        assert!(rows[0].x != rows[1].x && rows[1].x != rows[2].x && rows[0].x != rows[2].x);
    }
}

#[test]
fn the_time_limit_stops_after_the_initial_design_and_stays_stopped() {
    let mut plan = small("sphere", &[-1.0, -1.0], &[1.0, 1.0], 30);
    plan.control.max_time = Some(0.0);
    let dir = tempfile::tempdir().unwrap();
    let out = run(
        &plan,
        dir.path(),
        builtin(&plan).as_ref(),
        Options::default(),
    );
    assert_eq!(out.termination, Some(Termination::TimeLimit));
    assert_eq!(out.evaluations, 6);
    let st = State::read(dir.path()).unwrap().unwrap();
    assert_eq!(st.termination, Some(Termination::TimeLimit));
    let again = run(
        &plan,
        dir.path(),
        builtin(&plan).as_ref(),
        Options::default(),
    );
    assert_eq!(again.evaluations, 6);
    assert_eq!(again.termination, Some(Termination::TimeLimit));
}

#[test]
fn defaults_come_first_in_the_design() {
    let mut plan = small("sphere", &[-1.0, -1.0], &[1.0, 1.0], 12);
    for d in &mut plan.dimensions {
        d.default = Some(spotlang::plan::DefaultValue {
            tuning: 0.25,
            natural: spotlang::value::Value::Num(0.25),
        });
    }
    plan.control.design.include_defaults = true;
    plan.control.design.replicates = 1;
    engine::refresh_budget(&mut plan);
    let dir = tempfile::tempdir().unwrap();
    run(
        &plan,
        dir.path(),
        builtin(&plan).as_ref(),
        Options::default(),
    );
    let j = journal_of(dir.path());
    assert_eq!(j[0].x, vec![0.25, 0.25]);
    assert_eq!(j.iter().filter(|r| r.iteration == 0).count(), 7);
}

#[test]
fn spotlang_run_fills_a_run_folder_and_resumes_it() {
    use spotlang::cli::run::execute;
    use spotlang::engine::progress::Quiet;
    let plan = small("sphere", &[-1.0, -1.0], &[1.0, 1.0], 12);
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("runs").join("sphere");
    let src = "[experiment]\nname = \"sphere\"\n";
    let a = execute(
        &plan,
        Some((src, "spot")),
        root.path(),
        &dir,
        2,
        Box::new(Quiet),
    )
    .unwrap();
    assert_eq!(a.evaluations, 12);
    assert_eq!(std::fs::read_to_string(dir.join("spec.spot")).unwrap(), src);
    let stored: Plan =
        serde_json::from_str(&std::fs::read_to_string(dir.join("plan.json")).unwrap()).unwrap();
    assert_eq!(stored, plan);
    let st = State::read(&dir).unwrap().unwrap();
    assert_eq!((st.status, st.evaluations), (RunStatus::Finished, 12));
    assert_eq!(st.fingerprint, engine::run_dir::fingerprint(&plan));
    let b = execute(
        &plan,
        Some((src, "spot")),
        root.path(),
        &dir,
        1,
        Box::new(Quiet),
    )
    .unwrap();
    assert_eq!((b.replayed, b.best), (12, a.best));
    let mut other = plan.clone();
    other.control.seed_spot = 2;
    let err = execute(&other, None, root.path(), &dir, 1, Box::new(Quiet)).unwrap_err();
    assert!(
        err.to_string().contains("control.seed_spot: 1 → 2"),
        "{err}"
    );
}

#[test]
fn short_seeded_runs_find_the_optimum_region() {
    let mut branin = engine::box_plan("branin", &[-5.0, 0.0], &[10.0, 15.0], 30);
    branin.control.model.reinterpolate = true;
    let mut sphere = engine::box_plan("sphere", &[-5.0; 3], &[5.0; 3], 25);
    sphere.control.model.reinterpolate = true;
    for (plan, within) in [(branin, 0.45), (sphere, 0.25)] {
        let dir = tempfile::tempdir().unwrap();
        let out = run(
            &plan,
            dir.path(),
            builtin(&plan).as_ref(),
            Options::default(),
        );
        let (x, y) = out.best.expect("evaluations succeeded");
        eprintln!("{}: best {y} at {x:?}", plan.experiment.objective);
        assert!(
            y < within,
            "{}: best {y} at {x:?}",
            plan.experiment.objective
        );
    }
}

/// `spotlang run` killed with SIGKILL at several points, then rerun, ends with the journal of
/// an uninterrupted run (a real process kill, not a simulated one).
#[test]
fn spotlang_run_killed_by_signal_resumes_identically() {
    use std::process::{Command, Stdio};
    let root = tempfile::tempdir().unwrap();
    let spec = root.path().join("kill.toml");
    std::fs::write(
        &spec,
        "[experiment]\nname = \"kill\"\nobjective = \"branin\"\n\n\
         [tunevars.x1]\ntype = \"numeric\"\nlower = -5\nupper = 10\n\n\
         [tunevars.x2]\ntype = \"numeric\"\nlower = 0\nupper = 15\n\n\
         [control]\nfun_evals = 40\nseed_spot = 3\n\
         design = { type = \"lhd\", size = 8 }\n",
    )
    .unwrap();
    let bin = env!("CARGO_BIN_EXE_spotlang");
    let run_to = |dir: &Path| {
        Command::new(bin)
            .arg("run")
            .arg(&spec)
            .arg("--out")
            .arg(dir)
            .arg("--quiet")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spotlang starts")
    };
    let full = root.path().join("full");
    let out = run_to(&full).wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let want = journal_of(&full);
    assert_eq!(want.len(), 40);
    let dir = root.path().join("killed");
    let mut killed_early = 0;
    for lines in [3usize, 12, 25] {
        let mut child = run_to(&dir);
        let t0 = std::time::Instant::now();
        loop {
            let n =
                std::fs::read_to_string(dir.join("journal.jsonl")).map_or(0, |t| t.lines().count());
            if n >= lines || t0.elapsed().as_secs() > 60 {
                break;
            }
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_micros(200));
        }
        let finished_already = child.try_wait().unwrap().is_some();
        let _ = child.kill();
        let _ = child.wait();
        let n = journal_of(&dir).len();
        eprintln!(
            "asked to kill at {lines} lines: {n} in the journal, exited first: {finished_already}"
        );
        killed_early += usize::from(!finished_already && n < want.len());
    }
    // The run takes long enough (30 Kriging fits) for the kills to land mid-run.
    assert!(killed_early > 0, "no kill landed before the run finished");
    let out = run_to(&dir).wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(journal_of(&dir), want);
}

/// `model.exploit_last` covering every sequential evaluation is the same run as target `y`:
/// the switch takes nothing else from the tuner's stream.
#[test]
fn exploit_last_over_the_whole_sequential_phase_is_target_y() {
    let base = small("branin", &[-5.0, 0.0], &[10.0, 15.0], 14);
    let mut exploit = base.clone();
    exploit.control.model.exploit_last = 14;
    let mut mean = base.clone();
    mean.control.model.target = spotlang::plan::Target::Y;
    let (a, b, c) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    run(&exploit, a.path(), builtin(&base).as_ref(), opts_jobs(1));
    run(&mean, b.path(), builtin(&base).as_ref(), opts_jobs(1));
    run(&base, c.path(), builtin(&base).as_ref(), opts_jobs(1));
    assert_eq!(journal_of(a.path()), journal_of(b.path()));
    // …and it changes the run: EI and the mean propose different points.
    assert_ne!(journal_of(a.path()), journal_of(c.path()));
    // Only the last evaluations switch: the first sequential proposal of exploit_last = 2 is
    // EI's, the last two are the mean's.
    let mut late = base.clone();
    late.control.model.exploit_last = 2;
    let d = tempfile::tempdir().unwrap();
    run(&late, d.path(), builtin(&base).as_ref(), opts_jobs(1));
    let (jd, jc) = (journal_of(d.path()), journal_of(c.path()));
    assert_eq!(jd[..12], jc[..12]);
    assert_ne!(jd[12..], jc[12..]);
}

/// The Nelder–Mead polish changes the proposals, stays deterministic, and a killed run with it
/// resumes to the uninterrupted journal (it draws no random numbers).
#[test]
fn polished_runs_are_reproducible_and_resume() {
    let mut plan = small("branin", &[-5.0, 0.0], &[10.0, 15.0], 14);
    plan.control.optimizer.polish = 60;
    let f = builtin(&plan);
    let (a, b, c) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    run(&plan, a.path(), f.as_ref(), opts_jobs(1));
    run(&plan, b.path(), f.as_ref(), opts_jobs(2));
    let want = journal_of(a.path());
    assert_eq!(want, journal_of(b.path()));
    let mut plain = plan.clone();
    plain.control.optimizer.polish = 0;
    run(&plain, c.path(), f.as_ref(), opts_jobs(1));
    assert_eq!(want[..6], journal_of(c.path())[..6]);
    assert_ne!(want, journal_of(c.path()));
    let (_, resumed) = kill_and_resume(&plan, f.as_ref(), &[8, 3], 1);
    assert_eq!(resumed, want);
}

/// `model.escape` sets converged basins aside: the run is SPOT's until the first one, the
/// proposal that follows lies outside the zone, and the run stays the same for any job count
/// and across kills, basins included.
#[test]
fn escaping_runs_set_basins_aside_reproducibly() {
    let mut plan = small("branin", &[-5.0, 0.0], &[10.0, 15.0], 24);
    plan.control.model.escape = 1e-3;
    let f = builtin(&plan);
    let (a, b, c) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    let out = run(&plan, a.path(), f.as_ref(), opts_jobs(1));
    assert!(!out.escapes.is_empty(), "no basin was set aside");
    let types = [VarType::Numeric; 2];
    for e in &out.escapes {
        let next = &out.archive.x[e.evaluations];
        let r = e.zone.correlation(&types, next);
        assert!(
            r < engine::ESCAPE_CORRELATION,
            "proposal {next:?} after setting aside {:?}: correlation {r}",
            e.zone.center()
        );
        // The zone is centred on the best point of the data at the time.
        let best = out.archive.x[..e.evaluations]
            .iter()
            .zip(&out.archive.y)
            .filter(|(x, _)| {
                out.escapes
                    .iter()
                    .take_while(|o| !std::ptr::eq(*o, e))
                    .all(|o| o.zone.correlation(&types, x) < engine::ESCAPE_CORRELATION)
            })
            .min_by(|p, q| p.1.unwrap().total_cmp(&q.1.unwrap()))
            .unwrap();
        assert_eq!(e.zone.center(), best.0.as_slice());
        assert_eq!(e.best, best.1.unwrap());
    }
    // state.json keeps them for the reader of the run folder.
    let state = State::read(a.path()).unwrap().expect("state.json");
    let kept: Vec<(usize, f64, &[f64])> = state
        .escapes
        .iter()
        .map(|e| (e.evaluations, e.best, e.x.as_slice()))
        .collect();
    let made: Vec<(usize, f64, &[f64])> = out
        .escapes
        .iter()
        .map(|e| (e.evaluations, e.best, e.zone.center()))
        .collect();
    assert_eq!(kept, made);
    let want = journal_of(a.path());
    run(&plan, b.path(), f.as_ref(), opts_jobs(2));
    assert_eq!(want, journal_of(b.path()));
    let mut plain = plan.clone();
    plain.control.model.escape = 0.0;
    run(&plain, c.path(), f.as_ref(), opts_jobs(1));
    let first = out.escapes[0].evaluations;
    let spot = journal_of(c.path());
    assert_eq!(want[..first], spot[..first]);
    assert_ne!(want[first], spot[first]);
    let (resumed, journal) = kill_and_resume(&plan, f.as_ref(), &[first - 2, 3], 1);
    assert_eq!(journal, want);
    assert_eq!(resumed.escapes, out.escapes);
    // With the constant liar (two points per iteration) as well; a basin is centred on an
    // evaluated point, never on a pending proposal.
    let mut batched = plan.clone();
    batched.control.batch = 2;
    let (d, e) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let out = run(&batched, d.path(), f.as_ref(), opts_jobs(1));
    run(&batched, e.path(), f.as_ref(), opts_jobs(2));
    assert_eq!(journal_of(d.path()), journal_of(e.path()));
    assert!(!out.escapes.is_empty());
    for b in &out.escapes {
        assert!(
            out.archive.x[..b.evaluations]
                .iter()
                .any(|x| x == b.zone.center())
        );
    }
}

/// `model.type = "gp"` runs (noise-free with escape and a batch of 2, and noisy with
/// replicates) give one journal for any job count and across kills (the GP's warm start is
/// rebuilt by the replay), and differ from Kriging's after the design.
#[test]
fn gp_runs_are_reproducible_and_resume() {
    let mut branin = small("branin", &[-5.0, 0.0], &[10.0, 15.0], 20);
    branin.control.model.kind = spotlang::plan::ModelKind::Gp;
    branin.control.model.target = spotlang::plan::Target::Ei;
    branin.control.model.escape = 1e-3;
    let mut batched = branin.clone();
    batched.control.batch = 2;
    let mut noisy = noisy_grid(30, 3);
    noisy.control.model.kind = spotlang::plan::ModelKind::Gp;
    for plan in [branin, batched, noisy] {
        let mut kriging = plan.clone();
        kriging.control.model.kind = spotlang::plan::ModelKind::Kriging;
        let design = plan.control.design.size * plan.control.design.replicates.max(1);
        let f = builtin(&plan);
        reproducible_and_apart(&plan, f.as_ref(), &kriging, design, &[design + 3, 2]);
    }
}

/// Kriging's warm fits (`model.warm_fit`, noise-free with escape and a batch of 2, and noisy
/// with replicates) give one journal for any job count and across kills after the warm fits
/// began (the warm start is rebuilt by the replay), and differ from full searches once the
/// rows reach `WARM_FIT_MIN_ROWS`, not before.
#[test]
fn warm_fits_are_reproducible_and_resume() {
    let min = spotlang::surrogate::WARM_FIT_MIN_ROWS;
    let mut branin = small("branin", &[-5.0, 0.0], &[10.0, 15.0], min + 8);
    branin.control.model.target = spotlang::plan::Target::Ei;
    branin.control.model.escape = 1e-3;
    branin.control.model.warm_fit = 0.2;
    let mut batched = branin.clone();
    batched.control.batch = 2;
    let mut noisy = noisy_grid(min + 9, 3);
    noisy.control.model.warm_fit = 0.5;
    for plan in [branin, batched, noisy] {
        let mut full = plan.clone();
        full.control.model.warm_fit = 0.0;
        // Fits on fewer rows than the minimum are full searches: the same proposals (the
        // proposal from `min` rows is the first that may differ).
        let f = builtin(&plan);
        reproducible_and_apart(&plan, f.as_ref(), &full, min, &[min + 2, 3]);
    }
}

/// The GP's interpolating end game (`model.exploit_jitter`): the last `exploit_last`
/// proposals of a GP run (alone and in a batch of 2) come from fits with the smaller jitter,
/// which changes those and nothing before them, and the run gives one journal for any job
/// count and across kills inside the end game (its fits leave the GP's warm start alone).
#[test]
fn interpolating_end_game_is_reproducible_and_resumes() {
    use spotlang::plan::ModelKind;
    let mut branin = small("branin", &[-5.0, 0.0], &[10.0, 15.0], 24);
    branin.control.model.kind = ModelKind::Gp;
    branin.control.model.target = spotlang::plan::Target::Ei;
    branin.control.model.exploit_last = 6;
    let mut batched = branin.clone();
    batched.control.batch = 2;
    for plan in [branin, batched] {
        let mut end_game = plan.clone();
        end_game.control.model.exploit_jitter = 1e-10;
        let first = plan.control.fun_evals - plan.control.model.exploit_last;
        let f = builtin(&plan);
        reproducible_and_apart(&end_game, f.as_ref(), &plan, first, &[first + 2, 3]);
    }
}
/// Bent cigar, `x1² + 1e6 · (x2² + x3²)`, whose values span orders of magnitude over a design.
struct BentCigar;
impl Objective for BentCigar {
    fn evaluate(&self, p: &Params, _seed: u64) -> Result<Evaluation, EvalError> {
        let v = |k: &str| p[k].as_f64().unwrap_or(0.0);
        Ok(Evaluation::value(
            v("x1").powi(2) + 1e6 * (v("x2").powi(2) + v("x3").powi(2)),
        ))
    }
}

/// `model.compress_tail` changes the proposals after the design and nothing before it, and
/// gives one journal for any job count and across kills. (Whether it finds better points is
/// the benchmark suite's question: on BBOB's rotated bent cigar it does, by orders of
/// magnitude; on this unrotated 3-D one with SPOT's other settings it does not.)
#[test]
fn compressed_tail_is_reproducible_and_resumes() {
    let mut plan = small("sphere", &[-5.0; 3], &[5.0; 3], 30);
    plan.control.model.target = spotlang::plan::Target::Ei;
    plan.control.design.size = 10;
    engine::refresh_budget(&mut plan);
    let mut tail = plan.clone();
    tail.control.model.compress_tail = true;
    reproducible_and_apart(&tail, &BentCigar, &plan, 10, &[14, 5]);
}

/// `model.group_replicates` (Kriging fitted on the distinct configurations) gives one journal
/// for any job count and across kills. (Here it is also the ungrouped run's journal: the
/// grouped likelihood and predictions equal the ungrouped ones up to rounding, and DE's
/// choices rarely turn on the last bits; the unit tests of `surrogate` pin the equality.)
#[test]
fn grouped_replicates_are_reproducible_and_resume() {
    let mut plan = small("rosenbrock_noisy", &[-2.0; 3], &[2.0; 3], 36);
    plan.control.noise = true;
    plan.control.replicates = 3;
    plan.control.design.size = 5;
    plan.control.design.replicates = 3;
    plan.control.model.reinterpolate = false;
    plan.control.model.target = spotlang::plan::Target::Ei;
    plan.control.model.group_replicates = true;
    engine::refresh_budget(&mut plan);
    let f = builtin(&plan);
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    run(&plan, a.path(), f.as_ref(), opts_jobs(1));
    run(&plan, b.path(), f.as_ref(), opts_jobs(2));
    let want = journal_of(a.path());
    assert_eq!(want.len(), 36);
    assert_eq!(want, journal_of(b.path()));
    let (out, resumed) = kill_and_resume(&plan, f.as_ref(), &[17, 4], 2);
    assert!(out.replayed > 0);
    assert_eq!(resumed, want);
}

/// `sphere`, with every configuration's first replicate (seed `seed_fun` = 1) 100 better and
/// the others 100 worse: a configuration evaluated once looks far better than it is.
struct LuckyFirstSeed;
impl Objective for LuckyFirstSeed {
    fn evaluate(&self, p: &Params, seed: u64) -> Result<Evaluation, EvalError> {
        let x1 = p["x1"].as_f64().unwrap_or(0.0);
        let x2 = p["x2"].as_f64().unwrap_or(0.0);
        let luck = if seed == 1 { -100.0 } else { 100.0 };
        Ok(Evaluation::value(x1 * x1 + x2 * x2 + luck))
    }
}

#[test]
fn a_configuration_the_budget_cut_short_is_not_the_result() {
    // Design 6 × 3 = 18, then one new point of 3 and one cut to 1 evaluation by the budget.
    let mut plan = small("sphere", &[-2.0, -2.0], &[2.0, 2.0], 22);
    plan.control.noise = true;
    plan.control.replicates = 3;
    plan.control.design.replicates = 3;
    engine::refresh_budget(&mut plan);
    let dir = tempfile::tempdir().unwrap();
    let out = run(&plan, dir.path(), &LuckyFirstSeed, Options::default());
    let records = journal_of(dir.path());
    let configs = spotlang::analysis::best::configurations(&records);
    let last = configs.last().expect("configurations");
    assert_eq!((last.ys.len(), last.design_point), (1, false));
    let best = out.best_mean.expect("a result");
    assert_eq!(best.n, 3, "the result has all its replicates");
    // The case is a real one: by its mean alone the short configuration would win.
    assert!(last.mean().expect("one value") < best.mean);
    // The report's rule is the engine's.
    let by_mean = spotlang::analysis::best::best_by_mean(&records, &plan.control).expect("best");
    assert_eq!(
        (by_mean.x, by_mean.n, by_mean.mean),
        (best.x, best.n, best.mean)
    );
}

/// Without noise, the default profile's end game (`model.exploit_last`) does not spend an
/// evaluation on a configuration already evaluated: here the predicted minimum is a corner,
/// and a rounding transform maps a whole interval of `x1` onto its value 1, so the mean's
/// minimizer is soon a known configuration; those steps go to EI instead.
#[test]
fn the_end_game_evaluates_no_configuration_twice() {
    let spec = r#"
[experiment]
name = "corner"
objective = "sphere"

[tunevars.x1]
type = "numeric"
lower = 0
upper = 3
transform = "round(2^x)"

[tunevars.x2]
type = "numeric"
lower = 0.5
upper = 3

[control]
fun_evals = 30
seed_spot = 3
"#;
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("spec.toml"), spec).unwrap();
    let out =
        crate::support::spotlang_in(dir.path(), &["run", "spec.toml", "--out", "run", "--quiet"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plan = spotlang::frontend::compile_str(spec, spotlang::syntax::Format::Toml)
        .plan
        .expect("spec compiles");
    assert!(plan.control.model.exploit_last > 0 && !plan.control.noise);
    let journal = journal_of(&dir.path().join("run"));
    assert_eq!(journal.len(), 30);
    let start = 30 - plan.control.model.exploit_last;
    for (i, r) in journal.iter().enumerate().skip(start) {
        for e in &journal[..i] {
            assert!(
                !plan.same_configuration(&e.x, &r.x),
                "evaluation {i} repeats evaluation {}: {:?}",
                e.eval,
                r.params
            );
        }
    }
    // The corner is found: x1 = 1 (x in [0, log2 1.5)), x2 = 0.5.
    let best = journal
        .iter()
        .filter_map(|r| r.y)
        .fold(f64::INFINITY, f64::min);
    assert!(best < 1.25 + 1e-3, "best {best}");
    // The replacements draw from the tuner's stream, so a killed run (here twice inside the
    // end game) resumes to the same journal, as do two workers.
    let f = builtin(&plan);
    let (_, resumed) = kill_and_resume(&plan, f.as_ref(), &[start + 1, start + 4], 2);
    assert_eq!(resumed, journal);
}

/// One configuration is what the objective receives: a rounding transform's interval, an
/// integer's rounding and the last bits of a real are one; a real moved by a millionth of
/// its range is another.
#[test]
fn same_configuration_is_what_the_objective_receives() {
    use spotlang::transform::Transform;
    let mut plan = small("sphere", &[0.0, 4.0, -2.0], &[3.0, 9.0, 2.0], 20);
    plan.dimensions[1].transform = Transform::Pow2Round;
    plan.dimensions[2].var_type = VarType::Integer;
    let same = |a: &[f64], b: &[f64]| plan.same_configuration(a, b);
    let a = [1.0, 4.0, 1.0];
    assert!(same(&a, &a));
    assert!(same(&a, &[1.0, 4.007, 1.0]), "round(2^x): 16 both");
    assert!(!same(&a, &[1.0, 4.1, 1.0]), "round(2^4.1) = 17");
    assert!(same(&a, &[1.0, 4.0, 1.3]), "integer: 1 both");
    assert!(same(&a, &[1.0 + 4.0 * f64::EPSILON, 4.0, 1.0]));
    assert!(!same(&a, &[1.0 + 3e-6, 4.0, 1.0]));
    assert!(
        !same(&a, &[1.0, 4.0]),
        "a point of the wrong length is no configuration"
    );
}
