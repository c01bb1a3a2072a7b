//! The tutorial's actor and critic: layer layout, initialization, batched passes.
//!
//! `num_hidden` (H) replaces the four 256-unit layers (the actor's two hidden layers and the
//! critic's two after the concatenation); the chosen activation replaces relu in all seven
//! hidden Dense layers (the critic's 16/32/32 branch layers too), never in the output layers
//! (tanh × 2 for the actor, linear for the critic) — the reference script's mapping.

use super::layers::{Activation, Cache, Dense, glorot_limit};
use rand::Rng;
use rand::RngExt;

/// Observation width: cos θ, sin θ, θ̇.
pub const OBS: usize = 3;
/// The actor's output is `ACTION_BOUND · tanh(z)`.
pub const ACTION_BOUND: f32 = 2.0;
/// Limit of the actor's last kernel, U(±0.003) as in the tutorial.
pub const ACTOR_OUT_LIMIT: f32 = 0.003;

fn init_layer<R: Rng + ?Sized>(layer: &Dense, limit: f32, params: &mut [f32], rng: &mut R) {
    let n = layer.inputs * layer.outputs;
    for w in &mut params[layer.offset..layer.offset + n] {
        *w = rng.random_range(-limit..limit);
    }
    params[layer.offset + n..layer.end()].fill(0.0);
}

/// obs(3) → Dense(H) → Dense(H) → Dense(1, tanh) → × 2.
#[derive(Debug, Clone)]
pub struct Actor {
    pub l1: Dense,
    pub l2: Dense,
    pub out: Dense,
}

/// The activations of one actor pass.
#[derive(Debug, Clone)]
pub struct ActorCache {
    pub h1: Cache,
    pub h2: Cache,
    pub out: Cache,
    /// The actions, `ACTION_BOUND · out`.
    pub action: Vec<f32>,
}

impl Actor {
    pub fn new(hidden: usize, act: Activation) -> Actor {
        let l1 = Dense::new(OBS, hidden, 0, act);
        let l2 = Dense::new(hidden, hidden, l1.end(), act);
        let out = Dense::new(hidden, 1, l2.end(), Activation::Tanh);
        Actor { l1, l2, out }
    }

    pub fn len(&self) -> usize {
        self.out.end()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn init<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f32> {
        let mut p = vec![0.0; self.len()];
        for l in [&self.l1, &self.l2] {
            init_layer(l, glorot_limit(l.inputs, l.outputs), &mut p, rng);
        }
        init_layer(&self.out, ACTOR_OUT_LIMIT, &mut p, rng);
        p
    }

    pub fn cache(&self, rows: usize) -> ActorCache {
        ActorCache {
            h1: self.l1.cache(rows),
            h2: self.l2.cache(rows),
            out: self.out.cache(rows),
            action: vec![0.0; rows],
        }
    }

    /// μ(s) for `rows` observations (feature-major: 3 rows of `rows`).
    pub fn forward(&self, p: &[f32], obs: &[f32], rows: usize, c: &mut ActorCache) {
        self.l1.forward(p, obs, rows, &mut c.h1);
        self.l2.forward(p, &c.h1.out, rows, &mut c.h2);
        self.out.forward(p, &c.h2.out, rows, &mut c.out);
        for (a, t) in c.action[..rows].iter_mut().zip(&c.out.out[..rows]) {
            *a = ACTION_BOUND * t;
        }
    }

    /// Parameter gradients given the loss gradient w.r.t. the actions (`d_action`, consumed).
    #[allow(clippy::too_many_arguments)]
    pub fn backward(
        &self,
        p: &[f32],
        obs: &[f32],
        rows: usize,
        c: &ActorCache,
        d_action: &mut [f32],
        ws: &mut ActorGrads,
        grads: &mut [f32],
    ) {
        let d_out = &mut d_action[..rows];
        for g in d_out.iter_mut() {
            *g *= ACTION_BOUND;
        }
        self.out.output_to_preactivation(&c.out, rows, d_out);
        self.out
            .param_grads(&c.h2.out, d_out, rows, grads, &mut ws.scratch);
        let h = self.l2.outputs;
        self.out.input_grads(p, d_out, rows, 0..h, &mut ws.d2);
        self.l2.output_to_preactivation(&c.h2, rows, &mut ws.d2);
        self.l2
            .param_grads(&c.h1.out, &ws.d2, rows, grads, &mut ws.scratch);
        self.l2.input_grads(p, &ws.d2, rows, 0..h, &mut ws.d1);
        self.l1.output_to_preactivation(&c.h1, rows, &mut ws.d1);
        self.l1
            .param_grads(obs, &ws.d1, rows, grads, &mut ws.scratch);
    }

    pub fn grads_workspace(&self, rows: usize) -> ActorGrads {
        let h = self.l2.outputs;
        ActorGrads {
            d1: vec![0.0; rows * h],
            d2: vec![0.0; rows * h],
            scratch: vec![0.0; self.l2.scratch_len(rows)],
        }
    }
}

/// Scratch space of the actor's backward pass.
#[derive(Debug, Clone)]
pub struct ActorGrads {
    d1: Vec<f32>,
    d2: Vec<f32>,
    /// Batch-major copy of a pre-activation gradient, for the weight gradients.
    scratch: Vec<f32>,
}

/// State branch obs(3) → Dense(16) → Dense(32); action branch action(1) → Dense(32);
/// concatenated (state first, 64 wide) → Dense(H) → Dense(H) → Dense(1, linear).
#[derive(Debug, Clone)]
pub struct Critic {
    pub s1: Dense,
    pub s2: Dense,
    pub a1: Dense,
    pub h1: Dense,
    pub h2: Dense,
    pub q: Dense,
}

/// Width of the state branch's output; the action branch's output follows it.
const STATE_FEATURES: usize = 32;
const ACTION_FEATURES: usize = 32;
const CONCAT: usize = STATE_FEATURES + ACTION_FEATURES;

/// The activations of one critic pass.
#[derive(Debug, Clone)]
pub struct CriticCache {
    s1: Cache,
    s2: Cache,
    a1: Cache,
    concat: Vec<f32>,
    h1: Cache,
    h2: Cache,
    q: Cache,
}

impl CriticCache {
    /// Q(s, a) of the last forward pass.
    pub fn q(&self) -> &[f32] {
        &self.q.out
    }
}

/// Scratch space of the critic's backward passes.
#[derive(Debug, Clone)]
pub struct CriticGrads {
    dh2: Vec<f32>,
    dh1: Vec<f32>,
    /// Gradient w.r.t. the concatenation (state rows first), or its action rows alone.
    dconcat: Vec<f32>,
    ds1: Vec<f32>,
    /// Batch-major copy of a pre-activation gradient, for the weight gradients.
    scratch: Vec<f32>,
}

impl Critic {
    pub fn new(hidden: usize, act: Activation) -> Critic {
        let s1 = Dense::new(OBS, 16, 0, act);
        let s2 = Dense::new(16, STATE_FEATURES, s1.end(), act);
        let a1 = Dense::new(1, ACTION_FEATURES, s2.end(), act);
        let h1 = Dense::new(CONCAT, hidden, a1.end(), act);
        let h2 = Dense::new(hidden, hidden, h1.end(), act);
        let q = Dense::new(hidden, 1, h2.end(), Activation::Linear);
        Critic {
            s1,
            s2,
            a1,
            h1,
            h2,
            q,
        }
    }

    fn layers(&self) -> [&Dense; 6] {
        [&self.s1, &self.s2, &self.a1, &self.h1, &self.h2, &self.q]
    }

    pub fn len(&self) -> usize {
        self.q.end()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn init<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f32> {
        let mut p = vec![0.0; self.len()];
        for l in self.layers() {
            init_layer(l, glorot_limit(l.inputs, l.outputs), &mut p, rng);
        }
        p
    }

    pub fn cache(&self, rows: usize) -> CriticCache {
        CriticCache {
            s1: self.s1.cache(rows),
            s2: self.s2.cache(rows),
            a1: self.a1.cache(rows),
            concat: vec![0.0; rows * CONCAT],
            h1: self.h1.cache(rows),
            h2: self.h2.cache(rows),
            q: self.q.cache(rows),
        }
    }

    pub fn grads_workspace(&self, rows: usize) -> CriticGrads {
        let h = self.h1.outputs;
        CriticGrads {
            dh2: vec![0.0; rows * h],
            dh1: vec![0.0; rows * h],
            dconcat: vec![0.0; rows * CONCAT],
            ds1: vec![0.0; rows * 16],
            scratch: vec![0.0; self.h2.scratch_len(rows).max(rows * CONCAT)],
        }
    }

    /// Q(s, a) for `rows` samples (feature-major: obs 3 rows, actions 1 row of `rows`).
    pub fn forward(&self, p: &[f32], obs: &[f32], act: &[f32], rows: usize, c: &mut CriticCache) {
        self.s1.forward(p, obs, rows, &mut c.s1);
        self.s2.forward(p, &c.s1.out, rows, &mut c.s2);
        self.a1.forward(p, act, rows, &mut c.a1);
        // feature-major, the concatenation stacks the two branches' rows
        let (state, action) = c.concat[..rows * CONCAT].split_at_mut(rows * STATE_FEATURES);
        state.copy_from_slice(&c.s2.out[..rows * STATE_FEATURES]);
        action.copy_from_slice(&c.a1.out[..rows * ACTION_FEATURES]);
        self.h1.forward(p, &c.concat, rows, &mut c.h1);
        self.h2.forward(p, &c.h1.out, rows, &mut c.h2);
        self.q.forward(p, &c.h2.out, rows, &mut c.q);
    }

    /// Back from `dq` (the loss gradient w.r.t. Q, consumed) through the head to the
    /// concatenation's columns `cols`, leaving the head's pre-activation gradients in `ws`.
    #[allow(clippy::too_many_arguments)]
    fn backward_head(
        &self,
        p: &[f32],
        rows: usize,
        c: &CriticCache,
        dq: &mut [f32],
        ws: &mut CriticGrads,
        cols: std::ops::Range<usize>,
        mut grads: Option<&mut [f32]>,
    ) {
        let h = self.h1.outputs;
        let dq = &mut dq[..rows];
        if let Some(g) = grads.as_deref_mut() {
            self.q.param_grads(&c.h2.out, dq, rows, g, &mut ws.scratch);
        }
        self.q.input_grads(p, dq, rows, 0..h, &mut ws.dh2);
        self.h2.output_to_preactivation(&c.h2, rows, &mut ws.dh2);
        if let Some(g) = grads.as_deref_mut() {
            self.h2
                .param_grads(&c.h1.out, &ws.dh2, rows, g, &mut ws.scratch);
        }
        self.h2.input_grads(p, &ws.dh2, rows, 0..h, &mut ws.dh1);
        self.h1.output_to_preactivation(&c.h1, rows, &mut ws.dh1);
        if let Some(g) = grads {
            self.h1
                .param_grads(&c.concat, &ws.dh1, rows, g, &mut ws.scratch);
        }
        let width = cols.len();
        self.h1
            .input_grads(p, &ws.dh1, rows, cols, &mut ws.dconcat[..rows * width]);
    }

    /// Gradients of all critic parameters given `dq` (consumed); for the critic's own step.
    #[allow(clippy::too_many_arguments)]
    pub fn backward_params(
        &self,
        p: &[f32],
        obs: &[f32],
        act: &[f32],
        rows: usize,
        c: &CriticCache,
        dq: &mut [f32],
        ws: &mut CriticGrads,
        grads: &mut [f32],
    ) {
        self.backward_head(p, rows, c, dq, ws, 0..CONCAT, Some(&mut *grads));
        let (ds2, da1) = ws.dconcat[..rows * CONCAT].split_at_mut(rows * STATE_FEATURES);
        self.s2.output_to_preactivation(&c.s2, rows, ds2);
        self.s2
            .param_grads(&c.s1.out, ds2, rows, grads, &mut ws.scratch);
        self.s2.input_grads(p, ds2, rows, 0..16, &mut ws.ds1);
        self.s1.output_to_preactivation(&c.s1, rows, &mut ws.ds1);
        self.s1
            .param_grads(obs, &ws.ds1, rows, grads, &mut ws.scratch);
        self.a1.output_to_preactivation(&c.a1, rows, da1);
        self.a1.param_grads(act, da1, rows, grads, &mut ws.scratch);
    }

    /// dQ/da · dq for each sample (no parameter gradients): the actor's step goes through the
    /// critic only along the action branch.
    pub fn backward_action(
        &self,
        p: &[f32],
        rows: usize,
        c: &CriticCache,
        dq: &mut [f32],
        ws: &mut CriticGrads,
        d_action: &mut [f32],
    ) {
        self.backward_head(p, rows, c, dq, ws, STATE_FEATURES..CONCAT, None);
        let da1 = &mut ws.dconcat[..rows * ACTION_FEATURES];
        self.a1.output_to_preactivation(&c.a1, rows, da1);
        self.a1
            .input_grads(p, da1, rows, 0..1, &mut d_action[..rows]);
    }
}
