#!/usr/bin/env python3
"""DDPG on the inverted pendulum with Keras, as a function spotlang can tune.

`run_ddpg(num_hidden, critic_lr, actor_lr, gamma, tau, activation, max_episodes, seed)` trains
the agent of the Keras tutorial "Deep Deterministic Policy Gradient (DDPG)" (keras.io,
examples/rl/ddpg_pendulum) on Gymnasium's Pendulum-v1 dynamics and returns the negated mean
return of the last 40 episodes (all of them when there are fewer): smaller is better, as
spotlang minimizes.

Written for this repository from the tutorial's description; the pendulum is the few lines of
physics Gymnasium documents (g = 10, m = l = 1, dt = 0.05, |u| <= 2, |omega| <= 8, cost
theta^2 + 0.1 omega^2 + 0.001 u^2, 200 steps), so only numpy and TensorFlow are needed.
Without TensorFlow, `run_ddpg` raises an ImportError that names it, which the worker helper
turns into a failed evaluation with that reason.
"""
import math

EPISODE_STEPS = 200
MAX_SPEED, MAX_TORQUE, DT, G = 8.0, 2.0, 0.05, 10.0


class Pendulum:
    """Pendulum-v1: state (cos theta, sin theta, omega), action torque in [-2, 2]."""

    def __init__(self, rng):
        self.rng = rng
        self.theta = self.omega = 0.0

    def reset(self):
        self.theta = self.rng.uniform(-math.pi, math.pi)
        self.omega = self.rng.uniform(-1.0, 1.0)
        return self.observe()

    def observe(self):
        import numpy as np

        return np.array([math.cos(self.theta), math.sin(self.theta), self.omega], "float32")

    def step(self, u):
        u = min(max(float(u), -MAX_TORQUE), MAX_TORQUE)
        angle = (self.theta + math.pi) % (2 * math.pi) - math.pi
        cost = angle**2 + 0.1 * self.omega**2 + 0.001 * u**2
        self.omega += (3 * G / 2 * math.sin(self.theta) + 3.0 * u) * DT
        self.omega = min(max(self.omega, -MAX_SPEED), MAX_SPEED)
        self.theta += self.omega * DT
        return self.observe(), -cost


def run_ddpg(num_hidden=256, critic_lr=0.002, actor_lr=0.001, gamma=0.99, tau=0.005,
             activation="relu", max_episodes=100, seed=1, log=lambda line: None):
    try:
        import numpy as np
        import tensorflow as tf
        from tensorflow import keras
    except ImportError as e:
        raise ImportError(f"this objective needs TensorFlow and numpy ({e})") from e

    keras.utils.set_random_seed(seed)
    rng = np.random.default_rng(seed)
    env = Pendulum(np.random.default_rng(seed + 1_000_003))
    layers = keras.layers

    def actor_net():
        s = keras.Input(shape=(3,))
        h = layers.Dense(num_hidden, activation=activation)(s)
        h = layers.Dense(num_hidden, activation=activation)(h)
        init = keras.initializers.RandomUniform(-0.003, 0.003)
        a = layers.Dense(1, activation="tanh", kernel_initializer=init)(h) * MAX_TORQUE
        return keras.Model(s, a)

    def critic_net():
        s = keras.Input(shape=(3,))
        a = keras.Input(shape=(1,))
        hs = layers.Dense(32, activation=activation)(layers.Dense(16, activation=activation)(s))
        ha = layers.Dense(32, activation=activation)(a)
        h = layers.Concatenate()([hs, ha])
        h = layers.Dense(num_hidden, activation=activation)(h)
        h = layers.Dense(num_hidden, activation=activation)(h)
        return keras.Model([s, a], layers.Dense(1)(h))

    actor, critic = actor_net(), critic_net()
    actor_t, critic_t = actor_net(), critic_net()
    actor_t.set_weights(actor.get_weights())
    critic_t.set_weights(critic.get_weights())
    opt_a, opt_c = keras.optimizers.Adam(actor_lr), keras.optimizers.Adam(critic_lr)

    capacity, batch = 50_000, 64
    buf_s = np.zeros((capacity, 3), "float32")
    buf_a = np.zeros((capacity, 1), "float32")
    buf_r = np.zeros((capacity, 1), "float32")
    buf_n = np.zeros((capacity, 3), "float32")
    stored = 0

    @tf.function
    def learn(s, a, r, n):
        with tf.GradientTape() as tape:
            target = r + gamma * critic_t([n, actor_t(n, training=True)], training=True)
            q = critic([s, a], training=True)
            loss_c = tf.reduce_mean(tf.square(target - q))
        grads = tape.gradient(loss_c, critic.trainable_variables)
        opt_c.apply_gradients(zip(grads, critic.trainable_variables))
        with tf.GradientTape() as tape:
            loss_a = -tf.reduce_mean(critic([s, actor(s, training=True)], training=True))
        grads = tape.gradient(loss_a, actor.trainable_variables)
        opt_a.apply_gradients(zip(grads, actor.trainable_variables))

    @tf.function
    def soften(target, source):
        for t, w in zip(target.variables, source.variables):
            t.assign(w * tau + t * (1 - tau))

    returns = []
    for episode in range(max_episodes):
        s = env.reset()
        noise, total = 0.0, 0.0
        for _ in range(EPISODE_STEPS):
            # Ornstein-Uhlenbeck exploration noise: theta 0.15, sigma 0.2, dt 0.01.
            noise += 0.15 * -noise * 0.01 + 0.2 * math.sqrt(0.01) * rng.normal()
            a = float(actor(s[None, :])[0, 0]) + noise
            a = min(max(a, -MAX_TORQUE), MAX_TORQUE)
            n, r = env.step(a)
            i = stored % capacity
            buf_s[i], buf_a[i], buf_r[i], buf_n[i] = s, a, r, n
            stored += 1
            idx = rng.integers(0, min(stored, capacity), batch)
            learn(tf.constant(buf_s[idx]), tf.constant(buf_a[idx]),
                  tf.constant(buf_r[idx]), tf.constant(buf_n[idx]))
            soften(actor_t, actor)
            soften(critic_t, critic)
            total += r
            s = n
        returns.append(total)
        log(f"episode {episode + 1}: return {total:.2f}")
    last = returns[-40:]
    return -sum(last) / len(last), {"episode_returns": returns}
