"""The suite's cases: search spaces, budgets, seeds and objectives, shared by every tool.

A case is a dict:

    name      unique id, e.g. "bbob-f03-d05-b070"
    group     "bbob" | "yahpo" | "classic" | "mixed" (the win counts are per group)
    space     list of parameters, each {"name", "type": "float"|"int"|"cat", "low", "high",
              "log": bool, "choices": [...]}; every tool searches this same space
    budget    objective evaluations (distinct points times replicates)
    replicates evaluations per distinct point (1: noise-free); peers get budget/replicates
              trials, each the mean of `replicates` noisy evaluations
    seeds     the run seeds (tuner seed = objective seed = this; BBOB instance = this)
    problem   what the worker builds: {"kind": ..., ...}

`evaluate(problem, params, seed)` returns (y, score): y is what the tuner minimizes, score the
noise-free quality of that point (for BBOB f - f_opt, for YAHPO the surrogate's error, for
the noisy problem the noise-free value). A run's result is the score of its recommended point:
without noise the best evaluated point, with noise the point of best mean.

Standard library only at import time; numpy, cocoex and yahpo_gym are imported when a problem
needs them, so the case list can be built by any Python 3.
"""

import contextlib
import functools
import hashlib
import json
import math
import os
import random
import re
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
YAHPO_DATA = os.path.join(HERE, "data", "yahpo")

BBOB_FUNCTIONS = list(range(1, 25))
BBOB_DIMS = [2, 5, 10]
BBOB_INSTANCES = [1, 2, 3]

# A spread of lcbench's 34 OpenML tasks (every fifth in the scenario's list, plus the first).
LCBENCH_TASKS = ["3945", "7593", "34539", "126025", "146212", "167104", "168868", "189354"]
GLMNET_TASKS = ["40981", "41146", "1489", "1067"]


def ident(name):
    """A spec identifier for a parameter name (YAHPO's names may contain dots)."""
    s = re.sub(r"[^A-Za-z0-9_]", "_", name)
    return s if re.match(r"[A-Za-z_]", s) else "p_" + s


def flt(name, low, high, log=False):
    return {"name": name, "type": "float", "low": low, "high": high, "log": log}


def integer(name, low, high, log=False):
    return {"name": name, "type": "int", "low": low, "high": high, "log": log}


def cat(name, choices):
    return {"name": name, "type": "cat", "choices": list(choices)}


# --------------------------------------------------------------------------------------------
# the case list


def bbob_cases(full=False):
    out = []
    for d in BBOB_DIMS:
        budgets = [10 * d + 20, 50 * d]
        for b in budgets:
            if b == 50 * d and d >= 5 and not full:
                continue  # Optuna GP at 250 (500) trials in 5-D (10-D): --full (README)
            for f in BBOB_FUNCTIONS:
                out.append(
                    {
                        "name": f"bbob-f{f:02d}-d{d:02d}-b{b:03d}",
                        "group": "bbob",
                        "space": [flt(f"x{i + 1}", -5.0, 5.0) for i in range(d)],
                        "budget": b,
                        "replicates": 1,
                        "seeds": list(BBOB_INSTANCES),
                        "problem": {"kind": "bbob", "function": f, "dim": d},
                    }
                )
    return out


def lcbench_space():
    # lcbench's config_space.json: batch_size, max_units log-scaled integers, learning_rate
    # log-scaled; epoch and the task are fixed.
    return [
        integer("batch_size", 16, 512, log=True),
        flt("learning_rate", 1e-4, 1e-1, log=True),
        flt("max_dropout", 0.0, 1.0),
        integer("max_units", 64, 1024, log=True),
        flt("momentum", 0.1, 0.99),
        integer("num_layers", 1, 5),
        flt("weight_decay", 1e-5, 0.1),
    ]


def yahpo_cases():
    out = []
    for t in LCBENCH_TASKS:
        out.append(
            {
                "name": f"yahpo-lcbench-{t}",
                "group": "yahpo",
                "space": lcbench_space(),
                "budget": 50,
                "replicates": 1,
                "seeds": [1, 2, 3],
                "problem": {"kind": "yahpo", "scenario": "lcbench", "task": t},
            }
        )
    for t in GLMNET_TASKS:
        out.append(
            {
                "name": f"yahpo-glmnet-{t}",
                "group": "yahpo",
                "space": [flt("alpha", 0.0, 1.0), flt("s", 1e-4, 1e3, log=True)],
                "budget": 50,
                "replicates": 1,
                "seeds": [1, 2, 3],
                "problem": {"kind": "yahpo", "scenario": "iaml_glmnet", "task": t},
            }
        )
    return out


def classic_cases():
    seeds = list(range(1, 11))
    return [
        {
            "name": "branin-b050",
            "group": "classic",
            "space": [flt("x1", -5.0, 10.0), flt("x2", 0.0, 15.0)],
            "budget": 50,
            "replicates": 1,
            "seeds": seeds,
            "problem": {"kind": "branin"},
        },
        {
            "name": "hartmann6-b100",
            "group": "classic",
            "space": [flt(f"x{i + 1}", 0.0, 1.0) for i in range(6)],
            "budget": 100,
            "replicates": 1,
            "seeds": seeds,
            "problem": {"kind": "hartmann6"},
        },
        {
            # benches/quality.rs: 6-D Rosenbrock on [-2, 2]^6 plus N(0, 1) noise, 300
            # evaluations as 60 distinct points of 5 replicates.
            "name": "rosenbrock6-noisy-b300r5",
            "group": "classic",
            "space": [flt(f"x{i + 1}", -2.0, 2.0) for i in range(6)],
            "budget": 300,
            "replicates": 5,
            "seeds": seeds,
            "problem": {"kind": "rosenbrock_noisy", "sd": 1.0},
        },
    ]


def mixed_cases():
    space = [
        flt("x1", -5.0, 5.0),
        flt("x2", -5.0, 5.0),
        flt("x3", -5.0, 5.0),
        flt("rate", 1e-4, 1.0, log=True),
        integer("width", 1, 16),
        cat("kind", ["a", "b", "c", "d"]),
    ]
    return [
        {
            "name": "mixed-b060",
            "group": "mixed",
            "space": space,
            "budget": 60,
            "replicates": 1,
            "seeds": list(range(1, 11)),
            "problem": {"kind": "mixed"},
        }
    ]


def all_cases(full=False):
    return bbob_cases(full) + yahpo_cases() + classic_cases() + mixed_cases()


# --------------------------------------------------------------------------------------------
# objectives


def branin(x1, x2):
    a, b, c = 1.0, 5.1 / (4 * math.pi**2), 5 / math.pi
    r, s, t = 6.0, 10.0, 1 / (8 * math.pi)
    return a * (x2 - b * x1**2 + c * x1 - r) ** 2 + s * (1 - t) * math.cos(x1) + s


H6_ALPHA = [1.0, 1.2, 3.0, 3.2]
H6_A = [
    [10.0, 3.0, 17.0, 3.5, 1.7, 8.0],
    [0.05, 10.0, 17.0, 0.1, 8.0, 14.0],
    [3.0, 3.5, 1.7, 10.0, 17.0, 8.0],
    [17.0, 8.0, 0.05, 10.0, 0.1, 14.0],
]
H6_P = [
    [1312.0, 1696.0, 5569.0, 124.0, 8283.0, 5886.0],
    [2329.0, 4135.0, 8307.0, 3736.0, 1004.0, 9991.0],
    [2348.0, 1451.0, 3522.0, 2883.0, 3047.0, 6650.0],
    [4047.0, 8828.0, 8732.0, 5743.0, 1091.0, 381.0],
]


def hartmann6(x):
    total = 0.0
    for i in range(4):
        inner = sum(H6_A[i][j] * (x[j] - 1e-4 * H6_P[i][j]) ** 2 for j in range(6))
        total -= H6_ALPHA[i] * math.exp(-inner)
    return total


def rosenbrock(x):
    return sum(100.0 * (x[i + 1] - x[i] ** 2) ** 2 + (1.0 - x[i]) ** 2 for i in range(len(x) - 1))


# The mixed case: a rotated, level-dependent ellipsoid in three continuous coordinates, a
# log-scaled rate with a level-dependent optimum, an integer width with an interior optimum,
# and a factor whose levels move the optimum and add an offset. Global minimum 0 at level
# "c", x = MIXED_SHIFT["c"], log10(rate) = -2.5, width = 11.
MIXED_SHIFT = {"a": [2.0, -1.0, 3.0], "b": [-3.0, 2.5, -0.5], "c": [1.0, 1.0, -2.0], "d": [-1.5, -3.5, 1.5]}
MIXED_OFFSET = {"a": 0.4, "b": 0.9, "c": 0.0, "d": 0.2}
MIXED_RATE = {"a": -1.0, "b": -3.5, "c": -2.5, "d": -2.0}


def mixed(p):
    k = p["kind"]
    s = MIXED_SHIFT[k]
    z = [p["x1"] - s[0], p["x2"] - s[1], p["x3"] - s[2]]
    # a fixed rotation-like coupling, then an ellipsoid with condition 10
    u = [z[0] + 0.5 * z[1], z[1] - 0.5 * z[2], z[2] + 0.3 * z[0]]
    ell = u[0] ** 2 + 3.0 * u[1] ** 2 + 10.0 * u[2] ** 2
    rate = (math.log10(p["rate"]) - MIXED_RATE[k]) ** 2
    width = 0.05 * (p["width"] - 11) ** 2
    return 0.1 * ell + rate + width + MIXED_OFFSET[k]


@contextlib.contextmanager
def _stdout_to_stderr():
    """Send what a library prints on fd 1 to stderr (yahpo-gym prints a notice)."""
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    old = sys.stdout
    sys.stdout = sys.stderr
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        sys.stdout = old


@functools.lru_cache(maxsize=None)
def _bbob(function, dim, instance):
    import cocoex

    suite = cocoex.Suite(
        "bbob", "", f"function_indices:{function} dimensions:{dim} instance_indices:{instance}"
    )
    problem = suite[0]
    # f_opt: the value at x_opt, which cocoex writes to a file in the working directory.
    old = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        try:
            with _stdout_to_stderr():
                problem._best_parameter("print")
            with open("._bbob_problem_best_parameter.txt") as fh:
                xopt = [float(v) for v in fh.read().split()]
        finally:
            os.chdir(old)
    fopt = float(problem(xopt))
    return suite, problem, fopt


@functools.lru_cache(maxsize=None)
def _yahpo(scenario, task):
    with _stdout_to_stderr():
        from pathlib import Path

        from yahpo_gym import BenchmarkSet, local_config

        # yahpo_gym keeps its data path in one settings file (~/.config/yahpo_gym) that
        # init_config and set_data_path rewrite in place: workers starting at once read each
        # other's half-written file ("Could not load local_config!", or a None config), and
        # their first evaluation failed (5 runs in about 940 under --jobs 2). This process
        # writes a file of its own, removed once read: the library keeps the settings in
        # memory after that.
        fd, own = tempfile.mkstemp(prefix="yahpo-gym-config-")
        os.close(fd)
        local_config.settings_path = Path(own)
        try:
            local_config.init_config()
            local_config.set_data_path(YAHPO_DATA)
        finally:
            os.remove(own)
        bench = BenchmarkSet(scenario, active_session=True, multithread=False)
        bench.set_instance(task)
    return bench


@functools.lru_cache(maxsize=None)
def _surrogate_bounds(bench):
    """The numeric bounds of a YAHPO scenario's own configuration space, by name.

    YAHPO's spaces store their log-scaled bounds after a log/exp round trip, so they sit a
    hair inside the decimal bounds the suite declares: learning_rate's lower bound is
    1.0000000000000009e-4, not 1e-4, and ConfigSpace refuses 1e-4 itself. A tuner that
    proposes the declared corner exactly (spotlang's searches reach faces and corners) would
    see that evaluation fail, so values are moved onto the surrogate's bound instead. The move
    is below 1e-15 relative and changes nothing for a value already inside.
    """
    out = {}
    for hp in bench.get_opt_space().get_hyperparameters():
        lo, hi = getattr(hp, "lower", None), getattr(hp, "upper", None)
        if lo is not None and hi is not None:
            out[hp.name] = (lo, hi)
    return out


def _inside_surrogate_box(bench, params):
    cfg = dict(params)
    for name, (lo, hi) in _surrogate_bounds(bench).items():
        if name in cfg and isinstance(cfg[name], (int, float)):
            v = float(cfg[name])
            if v < lo or v > hi:
                cfg[name] = min(max(v, lo), hi)
    return cfg


def evaluate(problem, params, seed):
    """(y, score) of one evaluation; `seed` drives the noise (and is the BBOB instance)."""
    kind = problem["kind"]
    if kind == "bbob":
        _, p, fopt = _bbob(problem["function"], problem["dim"], seed_instance(problem, seed))
        x = [float(params[f"x{i + 1}"]) for i in range(problem["dim"])]
        v = float(p(x)) - fopt
        return v, v
    if kind == "yahpo":
        bench = _yahpo(problem["scenario"], problem["task"])
        cfg = _inside_surrogate_box(bench, params)
        with _stdout_to_stderr():
            if problem["scenario"] == "lcbench":
                cfg.update({"epoch": 52, "OpenML_task_id": problem["task"]})
                for k in ("batch_size", "max_units", "num_layers"):
                    cfg[k] = int(cfg[k])
                r = bench.objective_function([cfg])[0]
                v = 1.0 - float(r["val_accuracy"]) / 100.0
            else:
                cfg.update({"trainsize": 1.0, "task_id": problem["task"]})
                r = bench.objective_function([cfg])[0]
                v = float(r["mmce"])
        return v, v
    if kind == "branin":
        v = branin(float(params["x1"]), float(params["x2"]))
        return v, v
    if kind == "hartmann6":
        v = hartmann6([float(params[f"x{i + 1}"]) for i in range(6)])
        return v, v
    if kind == "rosenbrock_noisy":
        x = [float(params[f"x{i + 1}"]) for i in range(6)]
        truth = rosenbrock(x)
        return truth + problem["sd"] * noise(x, seed), truth
    if kind == "mixed":
        p = dict(params)
        p["width"] = int(p["width"])
        v = mixed(p)
        return v, v
    raise ValueError(f"unknown problem kind {kind!r}")


def noise(x, seed):
    """A standard normal draw that is a pure function of the point and the evaluation seed.

    Every tool evaluates replicate r of a point with seed = run seed + r - 1 (spotlang's rule),
    and the draw depends on the point too, so two points never share their noise. (The
    built-in `rosenbrock_noisy` of spotlang draws from the seed alone, so all points of one
    replicate index share the same noise; that would make the 5-replicate means noise-free
    in their ranking, and is not what a real noisy objective does.)
    """
    key = json.dumps([int(seed)] + [repr(float(v)) for v in x]).encode()
    h = int.from_bytes(hashlib.sha256(key).digest()[:8], "little")
    return random.Random(h).gauss(0.0, 1.0)


def seed_instance(problem, seed):
    """The BBOB instance of a run: the run's instance, fixed in the problem by the runner."""
    return problem.get("instance", 1)
