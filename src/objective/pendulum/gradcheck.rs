//! Backpropagation against central finite differences, for every layer type and activation.
//!
//! The networks run in f32, so the differences use a step of 2e-4 on losses of order one and
//! a tolerance above f32 rounding (≈ 5e-4 here) yet below the error of a wrong gradient (a
//! derivative off by 20 % in one activation fails all three tests). The step is small so that
//! a perturbation rarely carries a pre-activation across a relu kink, where the difference
//! quotient, not the gradient, is wrong.

// The checks perturb one parameter at a time while reading the gradient at the same index.
#![allow(clippy::needless_range_loop)]

use super::layers::{Activation, Dense};
use super::nets::{Actor, Critic};
use rand::SeedableRng;
use rand::{Rng, RngExt};
use rand_chacha::ChaCha8Rng;

const H: f32 = 2e-4;

fn close(analytic: f32, numeric: f64, what: &str) {
    let (a, n) = (f64::from(analytic), numeric);
    assert!(
        (a - n).abs() <= 2e-3 + 2e-2 * a.abs().max(n.abs()),
        "{what}: backprop {a} vs finite difference {n}"
    );
}

fn uniform(rng: &mut impl Rng, n: usize, lim: f32) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-lim..lim)).collect()
}

/// Central difference of `loss` along coordinate `i` of `x`.
fn diff(x: &mut [f32], i: usize, mut loss: impl FnMut(&[f32]) -> f64) -> f64 {
    let x0 = x[i];
    x[i] = x0 + H;
    let up = loss(x);
    x[i] = x0 - H;
    let down = loss(x);
    x[i] = x0;
    (up - down) / (f64::from(x0 + H) - f64::from(x0 - H))
}

const ALL: [Activation; 5] = [
    Activation::Linear,
    Activation::Relu,
    Activation::Swish,
    Activation::Sigmoid,
    Activation::Tanh,
];

#[test]
fn dense_layer_gradients_for_every_activation() {
    let (inputs, outputs, rows) = (5, 4, 3);
    for (k, act) in ALL.into_iter().enumerate() {
        let mut rng = ChaCha8Rng::seed_from_u64(100 + k as u64);
        // a bias offset in the vector, to check offsets are honoured
        let layer = Dense::new(inputs, outputs, 2, act);
        let mut p = uniform(&mut rng, layer.end(), 1.0);
        let mut x = uniform(&mut rng, rows * inputs, 1.5);
        let coef = uniform(&mut rng, rows * outputs, 1.0);
        let loss = |p: &[f32], x: &[f32]| {
            let mut c = layer.cache(rows);
            layer.forward(p, x, rows, &mut c);
            c.out.iter().zip(&coef).map(|(o, w)| f64::from(o * w)).sum()
        };
        let mut c = layer.cache(rows);
        layer.forward(&p, &x, rows, &mut c);
        let mut dz = coef.clone();
        layer.output_to_preactivation(&c, rows, &mut dz);
        let mut grads = vec![f32::NAN; layer.end()];
        let mut scratch = vec![0.0; layer.scratch_len(rows)];
        layer.param_grads(&x, &dz, rows, &mut grads, &mut scratch);
        let mut dx = vec![0.0; rows * inputs];
        layer.input_grads(&p, &dz, rows, 0..inputs, &mut dx);
        let mut dx_part = vec![0.0; rows * 2];
        layer.input_grads(&p, &dz, rows, 1..3, &mut dx_part);
        let xs = x.clone();
        for i in 2..layer.end() {
            let n = diff(&mut p, i, |p| loss(p, &xs));
            close(grads[i], n, &format!("{act:?} param {i}"));
        }
        assert!(grads[0].is_nan(), "parameters of other layers untouched");
        for i in 0..rows * inputs {
            let n = diff(&mut x, i, |x| loss(&p, x));
            close(dx[i], n, &format!("{act:?} input {i}"));
        }
        // feature-major: input units 1 and 2 are rows 1..3 of dx
        assert_eq!(&dx_part[..], &dx[rows..3 * rows]);
    }
}

/// Observations (feature-major) and actions for `rows` samples.
fn batch(rng: &mut impl Rng, rows: usize) -> (Vec<f32>, Vec<f32>) {
    let mut obs = vec![0.0; rows * 3];
    for r in 0..rows {
        let th: f32 = rng.random_range(-3.0..3.0);
        obs[r] = th.cos();
        obs[rows + r] = th.sin();
        obs[2 * rows + r] = rng.random_range(-8.0..8.0);
    }
    (obs, uniform(rng, rows, 2.0))
}

#[test]
fn critic_loss_gradient_for_every_hidden_activation() {
    let rows = 5;
    for (k, (_, act)) in Activation::HIDDEN.into_iter().enumerate() {
        let mut rng = ChaCha8Rng::seed_from_u64(200 + k as u64);
        let critic = Critic::new(6, act);
        let mut p = critic.init(&mut rng);
        // nonzero biases, so no pre-activation sits at a relu kink by construction (with zero
        // biases the action branch's z = w·a crosses 0 whenever a small w is perturbed)
        for l in [
            &critic.s1, &critic.s2, &critic.a1, &critic.h1, &critic.h2, &critic.q,
        ] {
            let bias = l.offset + l.inputs * l.outputs..l.end();
            for b in &mut p[bias] {
                *b = rng.random_range(0.05..0.2);
            }
        }
        let (obs, act_in) = batch(&mut rng, rows);
        let y = uniform(&mut rng, rows, 1.0);
        let mut cache = critic.cache(rows);
        let loss = |p: &[f32], cache: &mut _| {
            critic.forward(p, &obs, &act_in, rows, cache);
            let q: &[f32] = super::nets::CriticCache::q(cache);
            q.iter()
                .zip(&y)
                .map(|(q, y)| f64::from(q - y).powi(2))
                .sum::<f64>()
                / rows as f64
        };
        loss(&p, &mut cache);
        let mut dq: Vec<f32> = cache
            .q()
            .iter()
            .zip(&y)
            .map(|(q, y)| 2.0 * (q - y) / rows as f32)
            .collect();
        let mut ws = critic.grads_workspace(rows);
        let mut grads = vec![f32::NAN; critic.len()];
        critic.backward_params(
            &p, &obs, &act_in, rows, &cache, &mut dq, &mut ws, &mut grads,
        );
        let mut c2 = critic.cache(rows);
        for i in 0..critic.len() {
            let n = diff(&mut p, i, |p| loss(p, &mut c2));
            close(grads[i], n, &format!("critic {act:?} param {i}"));
        }
    }
}

#[test]
fn actor_loss_gradient_through_the_critic() {
    let rows = 4;
    for (k, (_, act)) in Activation::HIDDEN.into_iter().enumerate() {
        let mut rng = ChaCha8Rng::seed_from_u64(300 + k as u64);
        let actor = Actor::new(7, act);
        let critic = Critic::new(5, act);
        let mut pa = actor.init(&mut rng);
        // a larger last layer than U(±0.003), so tanh is not in its linear regime
        for w in &mut pa[actor.out.offset..] {
            *w *= 200.0;
        }
        let pc = critic.init(&mut rng);
        let (obs, _) = batch(&mut rng, rows);
        let mut ac = actor.cache(rows);
        let mut cc = critic.cache(rows);
        let mut loss = |pa: &[f32]| {
            actor.forward(pa, &obs, rows, &mut ac);
            critic.forward(&pc, &obs, &ac.action, rows, &mut cc);
            -cc.q().iter().map(|&q| f64::from(q)).sum::<f64>() / rows as f64
        };
        loss(&pa);
        let mut ac = actor.cache(rows);
        let mut cc = critic.cache(rows);
        actor.forward(&pa, &obs, rows, &mut ac);
        critic.forward(&pc, &obs, &ac.action, rows, &mut cc);
        let mut dq = vec![-1.0 / rows as f32; rows];
        let mut cws = critic.grads_workspace(rows);
        let mut d_action = vec![0.0; rows];
        critic.backward_action(&pc, rows, &cc, &mut dq, &mut cws, &mut d_action);
        let mut aws = actor.grads_workspace(rows);
        let mut grads = vec![f32::NAN; actor.len()];
        actor.backward(&pa, &obs, rows, &ac, &mut d_action, &mut aws, &mut grads);
        for i in 0..actor.len() {
            let n = diff(&mut pa, i, &mut loss);
            close(grads[i], n, &format!("actor {act:?} param {i}"));
        }
    }
}
