//! The DDPG agent of the Keras tutorial and its training loop on Pendulum-v1.
//!
//! Per environment step, in the tutorial's order: act (μ(s) + OU noise, clipped), step the
//! environment, record, sample a batch of 64, one critic step, one actor step against the
//! freshly updated critic, soft updates of both targets. Every buffer is allocated in
//! [`Ddpg::new`]; a step allocates nothing.

use super::adam::{Adam, soft_update};
use super::buffer::{Batch, Replay};
use super::denormal::FlushDenormals;
use super::env::{EPISODE_STEPS, MAX_TORQUE, Pendulum};
use super::layers::Activation;
use super::nets::{Actor, ActorCache, ActorGrads, Critic, CriticCache, CriticGrads, OBS};
use super::ou::OuNoise;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Replay capacity and batch size of the tutorial (`Buffer(50000, 64)`).
pub const BUFFER_CAPACITY: usize = 50_000;
pub const BATCH: usize = 64;

/// The tuned hyperparameters (the tutorial's defaults in [`Config::default`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    pub num_hidden: usize,
    pub actor_lr: f64,
    pub critic_lr: f64,
    pub gamma: f64,
    pub tau: f64,
    pub activation: Activation,
    pub max_episodes: usize,
}

impl Default for Config {
    fn default() -> Config {
        Config {
            num_hidden: 256,
            actor_lr: 0.001,
            critic_lr: 0.002,
            gamma: 0.99,
            tau: 0.005,
            activation: Activation::Relu,
            max_episodes: 100,
        }
    }
}

/// Independent random streams, all derived from the one evaluation seed: the same ChaCha key,
/// distinct stream numbers.
pub struct Streams {
    pub weights: ChaCha8Rng,
    pub noise: ChaCha8Rng,
    pub batches: ChaCha8Rng,
    pub resets: ChaCha8Rng,
}

impl Streams {
    pub fn new(seed: u64) -> Streams {
        let stream = |k: u64| {
            let mut r = ChaCha8Rng::seed_from_u64(seed);
            r.set_stream(k);
            r
        };
        Streams {
            weights: stream(1),
            noise: stream(2),
            batches: stream(3),
            resets: stream(4),
        }
    }
}

/// Everything a training run holds.
pub struct Ddpg {
    cfg: Config,
    actor: Actor,
    critic: Critic,
    pub actor_w: Vec<f32>,
    pub critic_w: Vec<f32>,
    actor_t: Vec<f32>,
    critic_t: Vec<f32>,
    actor_g: Vec<f32>,
    critic_g: Vec<f32>,
    actor_opt: Adam,
    critic_opt: Adam,
    noise: OuNoise,
    buffer: Replay,
    batch: Batch,
    streams: Streams,
    // scratch
    policy: ActorCache,
    actor_c: ActorCache,
    actor_ws: ActorGrads,
    critic_c: CriticCache,
    critic_ws: CriticGrads,
    y: Vec<f32>,
    dq: Vec<f32>,
    d_action: Vec<f32>,
    gamma: f32,
    tau: f32,
}

fn obs32(o: [f64; 3]) -> [f32; OBS] {
    [o[0] as f32, o[1] as f32, o[2] as f32]
}

impl Ddpg {
    pub fn new(cfg: Config, seed: u64) -> Ddpg {
        let mut streams = Streams::new(seed);
        let actor = Actor::new(cfg.num_hidden, cfg.activation);
        let critic = Critic::new(cfg.num_hidden, cfg.activation);
        // Keras builds actor, critic, then the targets and overwrites the targets with exact
        // copies; drawing the targets' own initial weights would change nothing.
        let actor_w = actor.init(&mut streams.weights);
        let critic_w = critic.init(&mut streams.weights);
        Ddpg {
            actor_t: actor_w.clone(),
            critic_t: critic_w.clone(),
            actor_g: vec![0.0; actor.len()],
            critic_g: vec![0.0; critic.len()],
            actor_opt: Adam::new(cfg.actor_lr as f32, actor.len()),
            critic_opt: Adam::new(cfg.critic_lr as f32, critic.len()),
            noise: OuNoise::new(),
            buffer: Replay::new(BUFFER_CAPACITY),
            batch: Batch::new(BATCH),
            policy: actor.cache(1),
            actor_c: actor.cache(BATCH),
            actor_ws: actor.grads_workspace(BATCH),
            critic_c: critic.cache(BATCH),
            critic_ws: critic.grads_workspace(BATCH),
            y: vec![0.0; BATCH],
            dq: vec![0.0; BATCH],
            d_action: vec![0.0; BATCH],
            gamma: cfg.gamma as f32,
            tau: cfg.tau as f32,
            actor_w,
            critic_w,
            actor,
            critic,
            streams,
            cfg,
        }
    }

    /// μ(s) for one observation (no noise).
    pub fn policy(&mut self, obs: &[f32; OBS]) -> f32 {
        self.actor.forward(&self.actor_w, obs, 1, &mut self.policy);
        self.policy.action[0]
    }

    /// One critic step, one actor step, soft updates, on a fresh batch from the buffer.
    pub fn learn(&mut self) {
        self.buffer
            .sample(&mut self.streams.batches, &mut self.batch);
        let b = &self.batch;
        let rows = BATCH;

        // Critic: y = r + γ·Q′(s′, μ′(s′)); loss = mean (y − Q(s, a))².
        self.actor
            .forward(&self.actor_t, &b.next_obs, rows, &mut self.actor_c);
        self.critic.forward(
            &self.critic_t,
            &b.next_obs,
            &self.actor_c.action,
            rows,
            &mut self.critic_c,
        );
        for ((y, r), q) in self.y.iter_mut().zip(&b.reward).zip(self.critic_c.q()) {
            *y = r + self.gamma * q;
        }
        self.critic
            .forward(&self.critic_w, &b.obs, &b.action, rows, &mut self.critic_c);
        let scale = 2.0 / rows as f32;
        for ((d, q), y) in self.dq.iter_mut().zip(self.critic_c.q()).zip(&self.y) {
            *d = scale * (q - y);
        }
        self.critic.backward_params(
            &self.critic_w,
            &b.obs,
            &b.action,
            rows,
            &self.critic_c,
            &mut self.dq,
            &mut self.critic_ws,
            &mut self.critic_g,
        );
        self.critic_opt.step(&mut self.critic_w, &self.critic_g);

        // Actor: loss = −mean Q(s, μ(s)) with the updated critic.
        self.actor
            .forward(&self.actor_w, &b.obs, rows, &mut self.actor_c);
        self.critic.forward(
            &self.critic_w,
            &b.obs,
            &self.actor_c.action,
            rows,
            &mut self.critic_c,
        );
        self.dq.fill(-1.0 / rows as f32);
        self.critic.backward_action(
            &self.critic_w,
            rows,
            &self.critic_c,
            &mut self.dq,
            &mut self.critic_ws,
            &mut self.d_action,
        );
        self.actor.backward(
            &self.actor_w,
            &b.obs,
            rows,
            &self.actor_c,
            &mut self.d_action,
            &mut self.actor_ws,
            &mut self.actor_g,
        );
        self.actor_opt.step(&mut self.actor_w, &self.actor_g);

        // Targets: actor first, then critic (order is immaterial, kept as the tutorial).
        soft_update(&mut self.actor_t, &self.actor_w, self.tau);
        soft_update(&mut self.critic_t, &self.critic_w, self.tau);
    }

    /// One 200-step episode from a fresh reset; returns the undiscounted sum of rewards.
    pub fn episode(&mut self) -> f64 {
        let mut env = Pendulum::from_state(0.0, 0.0);
        let mut obs = obs32(env.reset(&mut self.streams.resets));
        let mut ret = 0.0;
        for _ in 0..EPISODE_STEPS {
            let mu = self.policy(&obs);
            let noise = self.noise.sample(&mut self.streams.noise);
            let action = (f64::from(mu) + noise).clamp(-MAX_TORQUE, MAX_TORQUE);
            let (next, reward) = env.step(action);
            let next = obs32(next);
            self.buffer.record(&obs, action, reward, &next);
            ret += reward;
            self.learn();
            obs = next;
        }
        ret
    }

    /// Trains for `max_episodes` episodes with subnormals flushed to zero (as TensorFlow
    /// runs); the per-episode returns.
    pub fn train(&mut self) -> Vec<f64> {
        let _ftz = FlushDenormals::new();
        (0..self.cfg.max_episodes).map(|_| self.episode()).collect()
    }

    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// The networks' layouts (for gradient checks and FLOP counts).
    pub fn nets(&self) -> (&Actor, &Critic) {
        (&self.actor, &self.critic)
    }
}

/// −mean of the last 40 episode returns (all of them if fewer): the objective.
pub fn objective(returns: &[f64]) -> f64 {
    let tail = &returns[returns.len().saturating_sub(40)..];
    -tail.iter().sum::<f64>() / tail.len() as f64
}

/// Matrix FLOPs per environment step by the reference note's count: batched products
/// 2·64·(10H² + 403H + 2912), the batch-1 policy forward 2(H² + 4H), Adam 12 and the soft
/// update 3 per parameter.
pub fn flops_per_step(h: usize) -> f64 {
    let h = h as f64;
    let batched = 2.0 * BATCH as f64 * (10.0 * h * h + 403.0 * h + 2912.0);
    let policy = 2.0 * (h * h + 4.0 * h);
    let params = (h * h + 6.0 * h + 1.0) + (h * h + 67.0 * h + 673.0);
    batched + policy + 15.0 * params
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> Config {
        Config {
            num_hidden: 16,
            ..Config::default()
        }
    }

    #[test]
    fn targets_start_as_copies_and_follow_by_soft_updates() {
        let mut agent = Ddpg::new(small(), 4);
        assert_eq!(agent.actor_t, agent.actor_w);
        assert_eq!(agent.critic_t, agent.critic_w);
        agent
            .buffer
            .record(&[1.0, 0.0, 0.5], 0.3, -2.0, &[0.9, 0.1, 0.7]);
        let (actor_t0, critic_t0) = (agent.actor_t.clone(), agent.critic_t.clone());
        let (actor0, critic0) = (agent.actor_w.clone(), agent.critic_w.clone());
        agent.learn();
        assert_ne!(agent.actor_w, actor0, "the actor took a step");
        assert_ne!(agent.critic_w, critic0, "the critic took a step");
        let tau = agent.tau;
        for (t, (w, t0)) in agent
            .actor_t
            .iter()
            .zip(agent.actor_w.iter().zip(&actor_t0))
        {
            assert_eq!(*t, tau * w + (1.0 - tau) * t0);
        }
        for (t, (w, t0)) in agent
            .critic_t
            .iter()
            .zip(agent.critic_w.iter().zip(&critic_t0))
        {
            assert_eq!(*t, tau * w + (1.0 - tau) * t0);
        }
    }

    #[test]
    fn critic_fits_a_single_transition() {
        let mut agent = Ddpg::new(small(), 5);
        let (s, a, r, s2) = ([1.0, 0.0, 0.5], 0.3f32, -2.0f64, [0.9f32, 0.1, 0.7]);
        agent.buffer.record(&s, f64::from(a), r, &s2);
        let gap = |agent: &mut Ddpg| {
            let mut c = agent.critic.cache(1);
            agent
                .actor
                .forward(&agent.actor_t, &s2, 1, &mut agent.policy);
            let a2 = [agent.policy.action[0]];
            agent.critic.forward(&agent.critic_t, &s2, &a2, 1, &mut c);
            let y = r as f32 + agent.gamma * c.q()[0];
            agent.critic.forward(&agent.critic_w, &s, &[a], 1, &mut c);
            (y - c.q()[0]).abs()
        };
        let before = gap(&mut agent);
        for _ in 0..300 {
            agent.learn();
        }
        let after = gap(&mut agent);
        assert!(after < 0.1 * before, "|y − Q| {before} → {after}");
    }
}
