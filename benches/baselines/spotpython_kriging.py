"""spotpython's Kriging on the problem of `benches/kriging.rs`, for a side-by-side speed ratio.

Not part of CI and not needed to build or test spotlang: it is a measuring aid only. Run it
through `benches/baselines/side_by_side.sh`, which runs `cargo bench --bench kriging` and
then this script back to back, so both are measured in one run under the same load.

Install (a virtual environment outside the repository; the versions measured earlier):

    python3 -m venv "$SPOTPY_VENV"            # e.g. a folder next to the checkout
    "$SPOTPY_VENV/bin/pip" install spotpython==0.36.2 numpy==2.3.5

(spotpython 0.36.2's `Kriging.predict` fails with numpy >= 2.4, hence the numpy pin.)

Run alone (one BLAS thread, as the reference figures were taken):

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 \
        "$SPOTPY_VENV/bin/python" benches/baselines/spotpython_kriging.py [--quick]
        [--reps 3] [--reps-large 1] [--sizes 30,60,150,300] [--rust-output FILE]

With `--rust-output FILE` (the stdout of `cargo bench --bench kriging`) it also prints the
spotlang / spotpython comparison table.

The problem, as in benches/kriging.rs: k = 6, the same objective function, n = 30, 60, 150,
300 training points from a Latin hypercube in [0, 1]^6 (the best of 10 scrambled scipy
Latin hypercubes by maximin distance, like spotlang's `design::lhd` with 10 tries; the
points themselves differ from the Rust bench's, whose random stream is not numpy's), and
10,000 uniform probe points for the prediction timing.

spotpython settings, as close to the bench's `KrigingConfig::spot` (reinterpolate off) as
spotpython allows:
- `Kriging(method="regression")`: Gaussian kernel, one theta per dimension, a fitted
  nugget, no reinterpolation; bounds log10 theta in [-4, 2], log10 lambda in [-6, 0] as
  in spotlang (spotpython's defaults are [-3, 2] and [-9, 0]).
- MLE: spotpython 0.36.2's `Kriging.max_likelihood` calls scipy's `differential_evolution`
  with its defaults (popsize 15, maxiter 1000, tol 0.01, L-BFGS-B polish) and ignores
  `model_fun_evals`, so its budget cannot be set to SPOT's 200 (k + 1) = 1,400. The script
  counts the likelihood evaluations a fit really makes (by wrapping the instance's
  `_likelihood_exact`, the final evaluation at the optimum included) and reports the CPU
  seconds per evaluation beside spotlang's.
- Predict: `predict(X, return_std=True)` for the 10,000 probes (mean and sd, like the bench).
- EI search: as spotpython's `Spot.infill` does, each candidate is one
  `predict(x.reshape(1, -1), return_val="ei")` call, searched by scipy's
  `differential_evolution` with SPOT's DE shape: population 10 k = 60, 40 generations
  (maxiter 39), no polish, tol 0, F 0.8, CR 0.5, i.e. exactly 2,400 surrogate evaluations
  (counted and printed).

Timing: `time.process_time()` (CPU seconds of the process; one BLAS thread, so one core) and
wall seconds, median of `--reps` repetitions (MLE / DE seeds 124 + r and 100 + r), but only
`--reps-large` repetitions at n = 300 where one fit takes about a minute.
"""

import argparse
import os
import re
import statistics
import sys
import time
from importlib.metadata import version

import numpy as np
from scipy.optimize import differential_evolution
from scipy.spatial.distance import pdist
from scipy.stats import qmc

K = 6


def objective(x):
    """The bench's smooth anisotropic 6-D function, for rows of `x`."""
    x = np.atleast_2d(x)
    i = np.arange(x.shape[1], dtype=float)
    return np.sum((i + 1.0) * (x - 0.3) ** 2 + 0.2 * np.sin(3.0 * x + i), axis=1)


def lhd(n, rng, tries=10):
    """Best of `tries` scrambled Latin hypercubes in [0, 1]^K by maximin distance."""
    best, best_d = None, -1.0
    for _ in range(tries):
        x = qmc.LatinHypercube(d=K, rng=rng).random(n)
        d = pdist(x).min()
        if d > best_d:
            best, best_d = x, d
    return best


def timed(f):
    c0, t0 = time.process_time(), time.perf_counter()
    out = f()
    return out, time.perf_counter() - t0, time.process_time() - c0


def make_model(seed):
    from spotpython.surrogate.kriging import Kriging

    model = Kriging(
        method="regression",
        var_type=["num"] * K,
        seed=seed,
        min_theta=-4.0,
        max_theta=2.0,
        min_Lambda=-6.0,
        max_Lambda=0.0,
        kernel="gauss",
    )
    counter = {"likelihood": 0}
    inner = model._likelihood_exact

    def counted(x):
        counter["likelihood"] += 1
        return inner(x)

    # An instance attribute shadows the method: `likelihood` (the MLE objective) and
    # `fit`'s final evaluation both go through `self._likelihood_exact`.
    model._likelihood_exact = counted
    return model, counter


def ei_search(model, seed):
    count = {"ei": 0}

    def infill(x):
        count["ei"] += 1
        return float(model.predict(x.reshape(1, -1), return_val="ei")[0])

    res = differential_evolution(
        infill,
        bounds=[(0.0, 1.0)] * K,
        popsize=10,
        maxiter=39,
        tol=0.0,
        polish=False,
        mutation=0.8,
        recombination=0.5,
        rng=seed,
    )
    return res, count["ei"]


def parse_rust(path):
    """The per-n rows of `cargo bench --bench kriging`'s table: {n: dict}."""
    cell = r"([0-9.]+) \[([0-9.]+)\]"
    row = re.compile(rf"^\s*(\d+)\s+{cell}\s+{cell}\s+{cell}\s+(\S+)")  # lik./CPU-s may be inf
    evals = re.compile(r"\(NegLnLike .* (\d+) likelihood evaluations\)")
    out, last = {}, None
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            m = row.match(line)
            if m:
                v = [float(g) for g in m.groups()[1:7]]
                last = int(m.group(1))
                out[last] = dict(fit=v[0:2], predict=v[2:4], ei=v[4:6])
                continue
            m = evals.search(line)
            if m and last is not None:
                out[last]["evals"] = int(m.group(1))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="one repetition everywhere")
    ap.add_argument("--reps", type=int, default=3, help="repetitions for n < 300")
    ap.add_argument("--reps-large", type=int, default=1, help="repetitions for n >= 300")
    ap.add_argument("--sizes", default="30,60,150,300")
    ap.add_argument(
        "--rust-output",
        action="append",
        default=[],
        help="stdout of cargo bench --bench kriging (repeatable: one comparison per file)",
    )
    args = ap.parse_args()
    if args.quick:
        args.reps = args.reps_large = 1
    sizes = [int(s) for s in args.sizes.split(",")]

    try:
        from threadpoolctl import threadpool_info

        blas = ", ".join(
            f"{i.get('internal_api')} {i.get('version')} {i.get('architecture', '')} "
            f"threads={i.get('num_threads')}"
            for i in threadpool_info()
            if i.get("user_api") == "blas"
        )
    except ImportError:
        blas = "threadpoolctl not installed"
    print(
        f"spotpython {version('spotpython')}, numpy {np.__version__}, "
        f"scipy {version('scipy')}, Python {sys.version.split()[0]}"
    )
    print(f"BLAS: {blas}")
    print(
        "env: "
        + ", ".join(
            f"{v}={os.environ.get(v, 'unset')}"
            for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
        )
    )

    rng = np.random.default_rng(1)
    probes = rng.uniform(0.0, 1.0, size=(10_000, K))
    print(f"spotpython Kriging speed, k = {K}; median of {args.reps} runs "
          f"({args.reps_large} at n >= 300)")
    print("wall seconds, and in brackets CPU seconds of the process (one BLAS thread)")
    print(
        f"{'n':>5} {'fit s':>20} {'predict10k s':>20} {'EI-search s':>20} "
        f"{'lik./CPU-s':>12} {'lik. evals':>10} {'EI evals':>8}"
    )
    results = {}
    for n in sizes:
        x = lhd(n, rng)
        y = objective(x)
        reps = args.reps if n < 300 else args.reps_large
        t = [[] for _ in range(6)]
        evals, ei_evals, model = [], [], None
        for r in range(reps):
            model, counter = make_model(124 + r)
            _, w, c = timed(lambda: model.fit(x, y))
            t[0].append(w)
            t[1].append(c)
            evals.append(counter["likelihood"])

            (mean, sd), w, c = timed(lambda: model.predict(probes, return_std=True))
            assert np.isfinite(mean).all() and np.isfinite(sd).all(), "predict gave NaN"
            t[2].append(w)
            t[3].append(c)

            (res, n_ei), w, c = timed(lambda: ei_search(model, 100 + r))
            assert np.isfinite(res.fun), "EI search gave NaN"
            t[4].append(w)
            t[5].append(c)
            ei_evals.append(n_ei)
        v = [statistics.median(s) for s in t]
        ev = statistics.median(evals)
        results[n] = dict(fit=v[0:2], predict=v[2:4], ei=v[4:6], evals=ev,
                          evals_all=evals)

        def cell(w, c):
            return f"{w:.4f} [{c:.4f}]"

        print(
            f"{n:>5} {cell(v[0], v[1]):>20} {cell(v[2], v[3]):>20} {cell(v[4], v[5]):>20} "
            f"{ev / v[1]:>12.0f} {ev:>10.0f} {statistics.median(ei_evals):>8.0f}"
        )
        print(
            f"      (NegLnLike {float(model.negLnLike):.4f}, log10 θ "
            f"{[round(float(a), 2) for a in model.theta]}, log10 λ "
            f"{float(np.ravel(model.Lambda)[0]):.3f}, likelihood evaluations per fit {evals})",
            flush=True,
        )

    for rust_path in args.rust_output:
        rust = parse_rust(rust_path)
        print()
        print(f"spotlang ({rust_path}) vs spotpython, same run; CPU seconds (thread CPU for spotlang, process")
        print("CPU for spotpython), wall seconds in brackets; ratio = spotpython / spotlang.")
        print("spotlang's thread clock is coarse (a few ms, 0 for short sections): where its CPU")
        print("figure is under ~10 ms, read the wall ratios on the second line instead.")
        print(
            f"{'n':>5} {'fit py':>16} {'fit rs':>16} {'fit x':>7} {'fit+EI x':>9} "
            f"{'pred x':>7} {'py lik':>6} {'rs lik':>6} {'s/lik py':>9} {'s/lik rs':>9} "
            f"{'lik x':>6}"
        )

        def ratio(a, b, width):
            return f"{a / b:>{width - 1}.0f}x" if b > 0 else f"{'n/a':>{width}}"

        def per(a, b):
            return f"{a / b:>9.2e}" if a > 0 and b > 0 else f"{'n/a':>9}"

        for n, p in results.items():
            if n not in rust:
                print(f"{n:>5} (not in the Rust output)")
                continue
            q = rust[n]

            def pair(a):
                return f"{a[1]:.4f} [{a[0]:.4f}]"

            spl_py = p["fit"][1] / p["evals"]
            spl_rs = q["fit"][1] / q["evals"]
            print(
                f"{n:>5} {pair(p['fit']):>16} {pair(q['fit']):>16} "
                f"{ratio(p['fit'][1], q['fit'][1], 7)} "
                f"{ratio(p['fit'][1] + p['ei'][1], q['fit'][1] + q['ei'][1], 9)} "
                f"{ratio(p['predict'][1], q['predict'][1], 7)} {p['evals']:>6.0f} {q['evals']:>6} "
                f"{per(p['fit'][1], p['evals'])} {per(q['fit'][1], q['evals'])} "
                f"{ratio(spl_py, spl_rs, 6)}"
            )
            print(
                f"      wall: fit {ratio(p['fit'][0], q['fit'][0], 1)}, fit+EI "
                f"{ratio(p['fit'][0] + p['ei'][0], q['fit'][0] + q['ei'][0], 1)}, predict "
                f"{ratio(p['predict'][0], q['predict'][0], 1)}, s/lik py "
                f"{per(p['fit'][0], p['evals']).strip()} rs "
                f"{per(q['fit'][0], q['evals']).strip()} "
                f"({ratio(p['fit'][0] / p['evals'], q['fit'][0] / q['evals'], 1)}); "
                f"EI py {pair(p['ei'])} rs {pair(q['ei'])}"
            )

if __name__ == "__main__":
    main()
