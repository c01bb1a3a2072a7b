#!/usr/bin/env python3
"""A stand-in for a training function: a noisy bowl over three hyperparameters.

y is smallest (about 0) at width 48, lr 10^-2.5 and activation "relu"; the noise shrinks with
the fixed variable `epochs`, as a longer training run would average it out. Everything random
comes from the seed, so an evaluation is reproducible.
"""
import math
import random

from spotlang_worker import serve

OFFSET = {"relu": 0.0, "swish": 0.5, "sigmoid": 1.0}


def train(width, lr, activation, epochs, seed):
    if activation not in OFFSET:
        raise ValueError(f"unknown activation {activation!r}")
    rng = random.Random(seed)
    noise = rng.gauss(0.0, 0.3) / math.sqrt(epochs)
    loss = ((width - 48) / 32) ** 2 + (math.log10(lr) + 2.5) ** 2 + OFFSET[activation]
    return loss + noise, {"noise": noise}


# The glue: params arrive in the natural scale, named as in the spec.
def objective(params, seed):
    return train(**params, seed=seed)


if __name__ == "__main__":
    serve(objective)
