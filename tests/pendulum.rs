//! The `ddpg_pendulum` objective: environment against Gymnasium, determinism, a learning smoke
//! test, parameter checks, and (ignored, slow) the 10-seed learning check.

use crate::support::spotlang;
use spotlang::Pendulum;
use spotlang::objective::pendulum::agent::{Config, Ddpg, objective};
use spotlang::objective::pendulum::{DdpgPendulum, config};
use spotlang::objective::{EvalError, Objective};
use spotlang::value::{Params, Value};

#[derive(serde::Deserialize)]
struct Trajectory {
    theta0: f64,
    theta_dot0: f64,
    actions: Vec<f64>,
    states: Vec<[f64; 2]>,
    rewards: Vec<f64>,
    observations: Vec<[f64; 3]>,
}

#[derive(serde::Deserialize)]
struct Fixture {
    trajectories: Vec<Trajectory>,
}

/// Gymnasium's own trajectories (`tests/fixtures/pendulum/make_fixture.py`), step by step.
#[test]
fn environment_matches_gymnasium() {
    let text = include_str!("fixtures/pendulum/trajectories.json");
    let fx: Fixture = serde_json::from_str(text).expect("the committed fixture parses");
    assert!(fx.trajectories.len() >= 15);
    let (mut steps, mut clipped, mut beyond_torque) = (0, 0, 0);
    let mut worst = 0.0f64;
    for (k, t) in fx.trajectories.iter().enumerate() {
        let mut env = Pendulum::from_state(t.theta0, t.theta_dot0);
        for (i, &u) in t.actions.iter().enumerate() {
            let (obs, r) = env.step(u);
            let (th, thd) = env.state();
            let [th_g, thd_g] = t.states[i];
            assert!(
                (th - th_g).abs() < 1e-9 && (thd - thd_g).abs() < 1e-9,
                "trajectory {k} step {i}: state ({th}, {thd}) vs gymnasium ({th_g}, {thd_g})"
            );
            assert!(
                (r - t.rewards[i]).abs() < 1e-9,
                "trajectory {k} step {i}: reward {r} vs {}",
                t.rewards[i]
            );
            // Gymnasium's observation is float32
            for (o, g) in obs.iter().zip(&t.observations[i]) {
                assert!((o - g).abs() < 1e-6, "trajectory {k} step {i}: obs {obs:?}");
            }
            worst = worst
                .max((th - th_g).abs())
                .max((thd - thd_g).abs())
                .max((r - t.rewards[i]).abs());
            steps += 1;
            clipped += usize::from(thd_g.abs() == 8.0);
            beyond_torque += usize::from(u.abs() > 2.0);
        }
    }
    eprintln!(
        "{steps} steps, {clipped} at the velocity clip, {beyond_torque} torques beyond ±2; largest deviation {worst:e}"
    );
    // the fixture exercises what it claims to
    assert!(steps > 1000 && clipped > 50 && beyond_torque > 100);
}

fn params(pairs: &[(&str, Value)]) -> Params {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect()
}

fn small(episodes: i64) -> Params {
    params(&[
        ("num_hidden", Value::Int(16)),
        ("max_episodes", Value::Int(episodes)),
    ])
}

#[test]
fn same_seed_is_bit_identical_and_seeds_differ() {
    let f = DdpgPendulum;
    let p = small(2);
    let a = f.evaluate(&p, 7).expect("valid parameters");
    let b = f.evaluate(&p, 7).expect("valid parameters");
    let c = f.evaluate(&p, 8).expect("valid parameters");
    assert_eq!(a.y.to_bits(), b.y.to_bits());
    assert_eq!(a.info, b.info);
    assert_ne!(a.y, c.y);
}

#[test]
fn short_run_learns_within_the_reward_range() {
    let f = DdpgPendulum;
    let mut p = small(3);
    p.insert("activation".into(), Value::Str("swish".into()));
    let e = f.evaluate(&p, 1).expect("valid parameters");
    let info = e.info.expect("episode returns are reported");
    let returns: Vec<f64> = info["episode_returns"]
        .as_array()
        .expect("an array")
        .iter()
        .map(|v| v.as_f64().expect("numbers"))
        .collect();
    assert_eq!(returns.len(), 3);
    // each 200-step return lies in [−3254.7, 0]
    assert!(
        returns
            .iter()
            .all(|r| r.is_finite() && (-3254.8..=0.0).contains(r))
    );
    assert_eq!(e.y, objective(&returns));
    assert!((e.y + returns.iter().sum::<f64>() / 3.0).abs() < 1e-9);
}

#[test]
fn objective_averages_the_last_forty_returns() {
    let r: Vec<f64> = (0..50).map(|i| -f64::from(i)).collect();
    // last 40 are −10 … −49, mean −29.5
    assert_eq!(objective(&r), 29.5);
    assert_eq!(objective(&[-3.0, -5.0]), 4.0);
}

#[test]
fn defaults_and_invalid_parameters() {
    assert_eq!(config(&Params::new()), Ok(Config::default()));
    let bad = [
        ("num_hidden", Value::Int(0)),
        ("num_hidden", Value::Num(2.5)),
        ("actor_lr", Value::Num(0.0)),
        ("critic_lr", Value::Num(-1.0)),
        ("gamma", Value::Num(1.5)),
        ("gamma", Value::Num(0.0)),
        ("tau", Value::Num(f64::NAN)),
        ("activation", Value::Str("tanh".into())),
        ("activation", Value::Int(1)),
        ("max_episodes", Value::Int(0)),
        ("gamma", Value::Str("high".into())),
    ];
    for (k, v) in bad {
        let p = params(&[(k, v.clone())]);
        assert!(
            matches!(DdpgPendulum.evaluate(&p, 1), Err(EvalError::Invalid(_))),
            "{k} = {v} must be rejected"
        );
    }
    let ok = params(&[
        ("num_hidden", Value::Num(64.0)),
        ("gamma", Value::Num(1.0)),
        ("tau", Value::Int(1)),
        ("activation", Value::Str("sigmoid".into())),
    ]);
    let c = config(&ok).expect("valid");
    assert_eq!((c.num_hidden, c.gamma, c.tau), (64, 1.0, 1.0));
}

#[test]
fn policy_is_bounded_and_untrained_actor_is_near_zero() {
    let mut agent = Ddpg::new(Config::default(), 3);
    // the last layer starts at U(±0.003): |μ| is tiny before training
    let mu = agent.policy(&[1.0, 0.0, 0.0]);
    assert!(mu.abs() < 0.05, "{mu}");
    for w in &mut agent.actor_w {
        *w *= 1000.0;
    }
    let mu = agent.policy(&[0.3, -0.9, 7.0]);
    assert!(mu.abs() <= 2.0 && mu.abs() > 1.0, "{mu}");
}

/// The learning check: defaults, 100 episodes, seeds 1–10, against the book (183.62 ± 37.49)
/// and the Keras run here (187.76 ± 30.65). Slow (minutes); also `cargo bench --bench ddpg --
/// learning`.
#[test]
#[ignore]
fn defaults_learn_as_the_references_do() {
    let values: Vec<f64> = (1..=10)
        .map(|s| {
            DdpgPendulum
                .evaluate(&Params::new(), s)
                .expect("defaults are valid")
                .y
        })
        .collect();
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    eprintln!("values {values:?}\nmean {mean:.2} sd {sd:.2}");
    // Welch's t against the Keras run here; |t| < 2.9 is the two-sided 1 % level at ~18 df.
    let (m_ref, sd_ref) = (187.76, 30.65);
    let t = (mean - m_ref) / (sd * sd / n + sd_ref * sd_ref / 10.0).sqrt();
    assert!(t.abs() < 2.9, "mean {mean:.2} sd {sd:.2}: t = {t:.2}");
    assert!(sd > 5.0 && sd < 100.0, "seed spread {sd:.2}");
}

#[test]
fn eval_prints_the_value_alone_and_returns_on_stderr() {
    let out = spotlang(&[
        "eval",
        "ddpg_pendulum",
        "num_hidden=8",
        "max_episodes=2",
        "activation=sigmoid",
        "--seed",
        "5",
        "--verbose",
    ]);
    assert!(out.status.success(), "{out:?}");
    let stdout = String::from_utf8(out.stdout).expect("utf-8");
    let printed: f64 = stdout.trim().parse().expect("stdout is the value alone");
    let p = params(&[
        ("num_hidden", Value::Int(8)),
        ("max_episodes", Value::Int(2)),
        ("activation", Value::Str("sigmoid".into())),
    ]);
    let direct = DdpgPendulum.evaluate(&p, 5).expect("valid");
    assert_eq!(printed.to_bits(), direct.y.to_bits());
    let stderr = String::from_utf8(out.stderr).expect("utf-8");
    let episodes = stderr.lines().filter(|l| l.starts_with("episode")).count();
    assert_eq!(episodes, 2, "{stderr}");
}

#[test]
fn eval_rejects_bad_input_with_usage_exit_code() {
    for args in [
        &["eval", "ddpg_pendulum", "gamma=2"][..],
        &["eval", "ddpg_pendulum", "num_hidden"],
        &["eval", "no_such_objective"],
    ] {
        let out = spotlang(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {out:?}");
        assert!(out.stdout.is_empty());
        assert!(!out.stderr.is_empty());
    }
}

/// Counts this thread's heap allocations, to check that a training step allocates nothing.
/// (Per thread, so tests running beside it do not disturb the count.)
mod counting_alloc {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    thread_local! {
        static COUNT: Cell<usize> = const { Cell::new(0) };
    }

    pub struct Counting;

    // SAFETY: defers to the system allocator; the counter is a const-initialized thread-local
    // `Cell`, which needs no allocation itself.
    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            COUNT.with(|c| c.set(c.get() + 1));
            // SAFETY: same contract as the caller's.
            unsafe { System.alloc(layout) }
        }

        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            // SAFETY: same contract as the caller's.
            unsafe { System.dealloc(ptr, layout) }
        }

        unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
            COUNT.with(|c| c.set(c.get() + 1));
            // SAFETY: same contract as the caller's.
            unsafe { System.realloc(ptr, layout, new_size) }
        }
    }

    #[global_allocator]
    static GLOBAL: Counting = Counting;

    pub fn allocations() -> usize {
        COUNT.with(std::cell::Cell::get)
    }
}

#[test]
fn training_steps_allocate_nothing() {
    for act in ["relu", "swish"] {
        let cfg = config(&params(&[
            ("num_hidden", Value::Int(32)),
            ("activation", Value::Str(act.into())),
        ]))
        .expect("valid");
        let mut agent = Ddpg::new(cfg, 2);
        agent.episode(); // first use: kernel detection, lazy statics
        let before = counting_alloc::allocations();
        let ret = agent.episode();
        let after = counting_alloc::allocations();
        assert!(ret.is_finite());
        assert_eq!(after - before, 0, "{act}: a 200-step episode allocated");
    }
}
