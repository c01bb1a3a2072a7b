"""The DDPG training step of `cargo bench --bench ddpg -- steps` in Keras (TensorFlow), for a
speed ratio measured under the same machine load. Not part of CI; a measuring aid only.

Structured as the Keras example "Deep Deterministic Policy Gradient (DDPG)" (keras.io,
examples/rl/ddpg_pendulum) runs its training loop, with H hidden units instead of its 256:
actor 3 -> H -> H -> 1 (tanh, x2); critic state 3 -> 16 -> 32, action 1 -> 32, concatenated
64 -> H -> H -> 1; Adam (actor 1e-3, critic 2e-3), gamma 0.99, batch 64, f32; per environment
step: the policy forward on one state (an eager model call, as in the example), a batch drawn
from the buffer with numpy, one critic and one actor update in one `tf.function` (the
example's `update`), and the soft target updates in `tf.function`s (tau 0.005). The
environment (a few flops) is left out, as in spotlang's bench. Prints s/episode (200 steps;
best and median of the rounds, by process CPU time) per H and activation, in the table format
of torch_ddpg.py, which ddpg_side_by_side.sh reads.

Install (a virtual environment outside the repository):

    python3 -m venv "$KERAS_VENV" && "$KERAS_VENV/bin/pip" install tensorflow-cpu

Usage: python3 benches/baselines/keras_ddpg.py [--quick]
(ddpg_side_by_side.sh runs it with one intra- and one inter-op thread.)
"""

import os
import sys
import time

os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "2")

import numpy as np  # noqa: E402
import tensorflow as tf  # noqa: E402
from tensorflow import keras  # noqa: E402
from tensorflow.keras import layers  # noqa: E402


def make_actor(h, act):
    inp = layers.Input(shape=(3,))
    x = layers.Dense(h, activation=act)(inp)
    x = layers.Dense(h, activation=act)(x)
    init = keras.initializers.RandomUniform(minval=-0.003, maxval=0.003)
    out = layers.Dense(1, activation="tanh", kernel_initializer=init)(x) * 2.0
    return keras.Model(inp, out)


def make_critic(h, act):
    s_in = layers.Input(shape=(3,))
    s = layers.Dense(16, activation=act)(s_in)
    s = layers.Dense(32, activation=act)(s)
    a_in = layers.Input(shape=(1,))
    a = layers.Dense(32, activation=act)(a_in)
    x = layers.Concatenate()([s, a])
    x = layers.Dense(h, activation=act)(x)
    x = layers.Dense(h, activation=act)(x)
    return keras.Model([s_in, a_in], layers.Dense(1)(x))


def agent(h, act):
    actor, critic = make_actor(h, act), make_critic(h, act)
    t_actor, t_critic = make_actor(h, act), make_critic(h, act)
    t_actor.set_weights(actor.get_weights())
    t_critic.set_weights(critic.get_weights())
    a_opt, c_opt = keras.optimizers.Adam(1e-3), keras.optimizers.Adam(2e-3)
    gamma = 0.99

    @tf.function
    def update(s, a, r, s2):
        with tf.GradientTape() as tape:
            y = r + gamma * t_critic([s2, t_actor(s2, training=True)], training=True)
            q = critic([s, a], training=True)
            c_loss = tf.reduce_mean(tf.square(y - q))
        grads = tape.gradient(c_loss, critic.trainable_variables)
        c_opt.apply_gradients(zip(grads, critic.trainable_variables))
        with tf.GradientTape() as tape:
            q = critic([s, actor(s, training=True)], training=True)
            a_loss = -tf.reduce_mean(q)
        grads = tape.gradient(a_loss, actor.trainable_variables)
        a_opt.apply_gradients(zip(grads, actor.trainable_variables))

    tau = 0.005

    @tf.function
    def soft_update_actor():
        for t, w in zip(t_actor.variables, actor.variables):
            t.assign(w * tau + t * (1.0 - tau))

    @tf.function
    def soft_update_critic():
        for t, w in zip(t_critic.variables, critic.variables):
            t.assign(w * tau + t * (1.0 - tau))

    return actor, update, soft_update_actor, soft_update_critic


def episode(net, buf, rng, steps=200, batch=64):
    actor, update, soft_update_actor, soft_update_critic = net
    states, actions, rewards, nexts = buf
    obs = tf.convert_to_tensor(states[:1])
    for _ in range(steps):
        tf.squeeze(actor(obs))  # the policy's forward on one state, eager as in the example
        idx = rng.integers(0, states.shape[0], batch)
        update(
            tf.convert_to_tensor(states[idx]),
            tf.convert_to_tensor(actions[idx]),
            tf.convert_to_tensor(rewards[idx]),
            tf.convert_to_tensor(nexts[idx]),
        )
        soft_update_actor()
        soft_update_critic()


def main():
    quick = "--quick" in sys.argv
    tf.random.set_seed(1)
    rng = np.random.default_rng(1)
    n = 10_000
    buf = (
        rng.standard_normal((n, 3)).astype(np.float32),
        (rng.random((n, 1)) * 4 - 2).astype(np.float32),
        (-rng.random((n, 1)) * 16).astype(np.float32),
        rng.standard_normal((n, 3)).astype(np.float32),
    )
    print(
        f"tensorflow {tf.__version__}, keras {keras.__version__}, threads "
        f"intra {tf.config.threading.get_intra_op_parallelism_threads()} "
        f"inter {tf.config.threading.get_inter_op_parallelism_threads()}"
    )
    print("H    act     cpu best  cpu median  (s per 200-step episode, process CPU time)")
    for h, act, name in [(8, "relu", "relu"), (64, "relu", "relu"), (64, "swish", "swish"),
                         (256, "relu", "relu"), (256, "swish", "swish")]:
        net = agent(h, act)
        episode(net, buf, rng, steps=20)  # warm-up: traces the tf.functions
        rounds = []
        for _ in range(2 if quick else 5):
            t = time.process_time()
            episode(net, buf, rng)
            rounds.append(time.process_time() - t)
        rounds.sort()
        print(f"{h:<4} {name:<7} {rounds[0]:8.4f}  {rounds[len(rounds) // 2]:10.4f}", flush=True)


if __name__ == "__main__":
    tf.config.threading.set_intra_op_parallelism_threads(1)
    tf.config.threading.set_inter_op_parallelism_threads(1)
    main()
