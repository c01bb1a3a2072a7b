"""Optuna GPSampler reference runs for spotlang's quality benchmark (benches/quality.rs).

Re-measures the earlier Optuna GP baseline figures for Hartmann-6 and the noisy
Rosenbrock on the settings spotlang's bench uses (10 Hartmann-6 seeds, the [-2, 2]^6 box),
and adds a Rosenbrock budget matched to the replicated SPOT loop. Not part of CI and not run
by `cargo bench`: it needs Python, Optuna and torch, and takes tens of minutes.

Install (a virtual environment outside the repository; torch CPU-only is enough):

    python3 -m venv venv-optuna
    venv-optuna/bin/pip install optuna==5.1.0 torch scipy greenlet

(greenlet lets GPSampler batch its acquisition L-BFGS-B runs; without it Optuna warns and falls
back to sequential runs, about 1.7x slower, with slightly different float paths, so the numbers
differ in the last digits.)

Run (single-threaded math, as the baselines were measured):

    OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \
        venv-optuna/bin/python benches/baselines/optuna_reference.py [options]

Options: --part hartmann|rosenbrock|all (default all); --hartmann-seeds N (default 10:
seeds 1..N; 20 adds the 11-20 summary); --rosen-seeds N (default 5); --no-greenlet (run
as if greenlet were missing).

(a) Hartmann-6 on [0, 1]^6: GPSampler(seed=s, n_startup_trials=20), 100 trials; the score is
    the final best value (noise-free objective).
(b) 6-D Rosenbrock on [-2, 2]^6 plus N(0, 1) noise, the noise of trial t of seed s drawn from
    numpy's default_rng([s, t]) (so it is reproducible and independent of the sampler):
    (i)  300 single-evaluation trials, n_startup_trials=30 (the baseline's setting);
    (ii) 60 trials, n_startup_trials=30, each trial's value the mean of 5 noisy evaluations
         (the distinct-point budget of the replicated SPOT loop: 60 points x 5 = 300).
    The score is the true (noise-free) f at study.best_trial's params, i.e. at the best noisy
    observation (resp. best 5-replicate mean); also printed is the true f of the best trial by
    true value, which the optimizer cannot see, to show what the recommendation loses.

GPSampler is used with its defaults otherwise (deterministic_objective=False in all runs).
Saved output of one run: optuna_reference.out.txt beside this file.
"""

import argparse
import os
import platform
import statistics
import sys
import time

if "--no-greenlet" in sys.argv:
    # Make `import greenlet` fail so that GPSampler takes its sequential L-BFGS-B path.
    sys.modules["greenlet"] = None

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import optuna  # noqa: E402
import scipy  # noqa: E402
import torch  # noqa: E402

torch.set_num_threads(1)
optuna.logging.set_verbosity(optuna.logging.WARNING)

# Hartmann-6, standard constants (P in units of 1e-4); as in src/objective/functions.rs.
H6_ALPHA = np.array([1.0, 1.2, 3.0, 3.2])
H6_A = np.array(
    [
        [10.0, 3.0, 17.0, 3.5, 1.7, 8.0],
        [0.05, 10.0, 17.0, 0.1, 8.0, 14.0],
        [3.0, 3.5, 1.7, 10.0, 17.0, 8.0],
        [17.0, 8.0, 0.05, 10.0, 0.1, 14.0],
    ]
)
H6_P = 1e-4 * np.array(
    [
        [1312.0, 1696.0, 5569.0, 124.0, 8283.0, 5886.0],
        [2329.0, 4135.0, 8307.0, 3736.0, 1004.0, 9991.0],
        [2348.0, 1451.0, 3522.0, 2883.0, 3047.0, 6650.0],
        [4047.0, 8828.0, 8732.0, 5743.0, 1091.0, 381.0],
    ]
)
H6_MIN = -3.322368011415515
H6_ARGMIN = [0.20168951, 0.15001070, 0.47687398, 0.27533243, 0.31165162, 0.65730053]


def hartmann6(x):
    x = np.asarray(x, dtype=float)
    return float(-np.sum(H6_ALPHA * np.exp(-np.sum(H6_A * (x - H6_P) ** 2, axis=1))))


def rosenbrock(x):
    x = np.asarray(x, dtype=float)
    return float(np.sum(100.0 * (x[1:] - x[:-1] ** 2) ** 2 + (1.0 - x[:-1]) ** 2))


def params_vector(params, k):
    return [params[f"x{j}"] for j in range(k)]


def suggest(trial, k, lo, hi):
    return [trial.suggest_float(f"x{j}", lo, hi) for j in range(k)]


def run_hartmann(seed):
    def objective(trial):
        return hartmann6(suggest(trial, 6, 0.0, 1.0))

    sampler = optuna.samplers.GPSampler(seed=seed, n_startup_trials=20)
    study = optuna.create_study(direction="minimize", sampler=sampler)
    t0 = time.perf_counter()
    study.optimize(objective, n_trials=100)
    wall = time.perf_counter() - t0
    return study.best_value, params_vector(study.best_params, 6), wall


def run_rosenbrock(seed, n_trials, replicates):
    def objective(trial):
        x = suggest(trial, 6, -2.0, 2.0)
        noise = np.random.default_rng([seed, trial.number]).normal(0.0, 1.0, size=replicates)
        return rosenbrock(x) + float(np.mean(noise))

    sampler = optuna.samplers.GPSampler(seed=seed, n_startup_trials=30)
    study = optuna.create_study(direction="minimize", sampler=sampler)
    t0 = time.perf_counter()
    study.optimize(objective, n_trials=n_trials)
    wall = time.perf_counter() - t0
    rec = params_vector(study.best_trial.params, 6)
    true_rec = rosenbrock(rec)
    true_all = [rosenbrock(params_vector(t.params, 6)) for t in study.trials]
    return study.best_value, true_rec, min(true_all), wall


def summary(label, values):
    print(
        f"  {label}: median {statistics.median(values):.5f}, worst {max(values):.5f}, "
        f"best {min(values):.5f}, seeds below -3.30: {sum(v < -3.30 for v in values)}"
        f" of {len(values)}",
        flush=True,
    )


def part_hartmann(n_seeds):
    print("\n(a) Hartmann-6, GPSampler(seed=s, n_startup_trials=20), 100 trials", flush=True)
    print(f"  check: f(argmin) = {hartmann6(H6_ARGMIN):.6f} (optimum {H6_MIN:.6f})", flush=True)
    print("  seed  final best  wall s   best x", flush=True)
    best = {}
    for s in range(1, n_seeds + 1):
        value, x, wall = run_hartmann(s)
        best[s] = value
        xs = ", ".join(f"{v:.4f}" for v in x)
        print(f"  {s:4d}  {value:10.5f}  {wall:6.1f}   ({xs})", flush=True)
    for lo, hi in ((1, 5), (1, 10), (11, 20)):
        vals = [best[s] for s in range(lo, hi + 1) if s in best]
        if len(vals) == hi - lo + 1:
            summary(f"seeds {lo}-{hi}", vals)
    if n_seeds > 10:
        summary(f"seeds 1-{n_seeds}", list(best.values()))


def part_rosenbrock(n_seeds):
    budgets = (
        ("(i) 300 trials x 1 evaluation, n_startup_trials=30", 300, 1),
        ("(ii) 60 trials x mean of 5 evaluations, n_startup_trials=30", 60, 5),
    )
    for title, n_trials, reps in budgets:
        print(f"\n(b) noisy 6-D Rosenbrock on [-2, 2]^6, N(0, 1) noise: {title}", flush=True)
        print("  seed  best observed  true f at best_trial  best true f of all trials  wall s",
              flush=True)
        rec, oracle = [], []
        for s in range(1, n_seeds + 1):
            observed, true_rec, true_best, wall = run_rosenbrock(s, n_trials, reps)
            rec.append(true_rec)
            oracle.append(true_best)
            print(f"  {s:4d}  {observed:13.4f}  {true_rec:19.4f}  {true_best:25.4f}  {wall:6.1f}",
                  flush=True)
        spans = sorted({min(3, n_seeds), n_seeds})
        for seeds in spans:
            label = f"seeds 1-{seeds}"
            print(f"  {label}: true f at best_trial median {statistics.median(rec[:seeds]):.4f}"
                  f" (worst {max(rec[:seeds]):.4f}); best-true-f median "
                  f"{statistics.median(oracle[:seeds]):.4f}", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", choices=("hartmann", "rosenbrock", "all"), default="all")
    ap.add_argument("--hartmann-seeds", type=int, default=10)
    ap.add_argument("--rosen-seeds", type=int, default=5)
    ap.add_argument("--no-greenlet", action="store_true",
                    help="run as if greenlet were not installed (sequential L-BFGS-B)")
    args = ap.parse_args()
    try:
        import greenlet

        batched = f"greenlet {greenlet.__version__} (batched L-BFGS-B)"
    except ImportError:
        batched = "no greenlet (sequential L-BFGS-B)"
    print(f"python {platform.python_version()}, optuna {optuna.__version__}, "
          f"torch {torch.__version__} ({torch.get_num_threads()} thread), numpy {np.__version__},"
          f" scipy {scipy.__version__}, {batched}; {' '.join(sys.argv[1:]) or '(defaults)'}", flush=True)
    t0 = time.perf_counter()
    if args.part in ("hartmann", "all"):
        part_hartmann(args.hartmann_seeds)
    if args.part in ("rosenbrock", "all"):
        part_rosenbrock(args.rosen_seeds)
    print(f"\ntotal wall {time.perf_counter() - t0:.1f} s", flush=True)


if __name__ == "__main__":
    main()
