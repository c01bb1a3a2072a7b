#!/usr/bin/env python3
"""Checks of the suite's own pieces (seconds): `python3 benches/suite/selftest.py [--spotlang BIN]`.

- the test functions at their known minima (Branin, Hartmann-6, the mixed case: 0) and BBOB's
  f - f_opt at the optimum cocoex reports (0 for every function, D = 2);
- the noise: a pure function of (seed, point), different for different points, about N(0, 1);
- a YAHPO evaluation leaves stdout clean (the worker protocol needs it);
- with --spotlang: `spotlang check` accepts the spec written for one case of each group, and
  `spotlang plan` shows the log-scaled and integer parameters as intended.
"""

import argparse
import io
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import problems  # noqa: E402
import run  # noqa: E402


def close(a, b, tol):
    assert abs(a - b) <= tol, f"{a} != {b} (tolerance {tol})"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--spotlang", default=None)
    args = ap.parse_args()

    close(problems.branin(math.pi, 2.275), 0.397887357729738, 1e-12)
    argmin = [0.20168951, 0.15001070, 0.47687398, 0.27533243, 0.31165162, 0.65730053]
    close(problems.hartmann6(argmin), -3.322368011415515, 1e-7)
    best = {"x1": 1.0, "x2": 1.0, "x3": -2.0, "rate": 10**-2.5, "width": 11, "kind": "c"}
    close(problems.mixed(best), 0.0, 1e-12)
    for k in "abd":
        s = problems.MIXED_SHIFT[k]
        p = {"x1": s[0], "x2": s[1], "x3": s[2], "rate": 10 ** problems.MIXED_RATE[k], "width": 11, "kind": k}
        close(problems.mixed(p), problems.MIXED_OFFSET[k], 1e-12)
    print("test functions: ok")

    import cocoex

    for f in problems.BBOB_FUNCTIONS:
        for inst in (1, 2):
            suite, p, fopt = problems._bbob(f, 2, inst)
            old = os.getcwd()
            with tempfile.TemporaryDirectory() as tmp:
                os.chdir(tmp)
                p._best_parameter("print")
                with open("._bbob_problem_best_parameter.txt") as fh:
                    xopt = [float(v) for v in fh.read().split()]
                os.chdir(old)
            y, score = problems.evaluate({"kind": "bbob", "function": f, "dim": 2, "instance": inst}, {"x1": xopt[0], "x2": xopt[1]}, inst)
            close(y, 0.0, 1e-9)
            y, _ = problems.evaluate({"kind": "bbob", "function": f, "dim": 2, "instance": inst}, {"x1": 4.9, "x2": -4.9}, inst)
            assert y > 0, (f, inst, y)
    del cocoex
    print("bbob f - f_opt at x_opt: ok")

    a = problems.noise([0.1, 0.2], 3)
    assert a == problems.noise([0.1, 0.2], 3)
    assert a != problems.noise([0.1, 0.2], 4)
    assert a != problems.noise([0.1, 0.2000001], 3)
    draws = [problems.noise([i * 0.01, 0.5], 1) for i in range(4000)]
    close(statistics.mean(draws), 0.0, 0.06)
    close(statistics.stdev(draws), 1.0, 0.05)
    print("noise: ok")

    # fd 1 must stay clean while YAHPO loads and evaluates
    r, w = os.pipe()
    saved = os.dup(1)
    os.dup2(w, 1)
    try:
        y, _ = problems.evaluate(
            {"kind": "yahpo", "scenario": "lcbench", "task": "3945"},
            {"batch_size": 64, "learning_rate": 0.01, "max_dropout": 0.2, "max_units": 256, "momentum": 0.9, "num_layers": 3, "weight_decay": 0.01},
            1,
        )
        y2, _ = problems.evaluate({"kind": "yahpo", "scenario": "iaml_glmnet", "task": "1489"}, {"alpha": 0.5, "s": 0.01}, 1)
        sys.stdout.flush()
    finally:
        os.dup2(saved, 1)
        os.close(w)
    leaked = os.read(r, 65536)
    assert not leaked, f"YAHPO wrote to stdout: {leaked[:200]!r}"
    assert 0.0 <= y <= 1.0 and 0.0 <= y2 <= 1.0, (y, y2)
    print(f"yahpo: ok (lcbench 3945 error {y:.4f}, glmnet 1489 mmce {y2:.4f}, stdout clean)")

    if args.spotlang:
        cases = {c["group"]: c for c in problems.all_cases() if c["group"] != "classic"}
        cases["classic"] = next(c for c in problems.all_cases() if c["replicates"] > 1)
        with tempfile.TemporaryDirectory() as tmp:
            for g, c in cases.items():
                pf = os.path.join(tmp, f"{g}.json")
                with open(pf, "w") as fh:
                    json.dump(c["problem"], fh)
                spec = os.path.join(tmp, f"{g}.toml")
                with open(spec, "w") as fh:
                    fh.write(run.spec_text(c, 1, None, sys.executable, pf))
                chk = subprocess.run([args.spotlang, "check", spec], capture_output=True, text=True)
                assert chk.returncode == 0, chk.stdout + chk.stderr
                plan = json.loads(subprocess.run([args.spotlang, "plan", spec, "--format", "json"], capture_output=True, text=True, check=True).stdout)
                text = json.dumps(plan)
                for v in c["space"]:
                    assert problems.ident(v["name"]) in text, v["name"]
            print(f"spotlang check/plan of the written specs ({', '.join(cases)}): ok")
    print("selftest passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
