"""How much a case's verdict against random search rests on its three draws.

The suite runs each BBOB case at instances 1-3 with the tuner's seed equal to the instance:
three draws, whose median decides "at least as good as random". This script draws more: for
each instance 1-3 and tuner seeds 1..K (the instance fixed), it runs spotlang (the suite's own
spec, under the default profile unless `--profile` names another) and Optuna's RandomSampler (the suite's `random` peer) with
the case's budget, and prints both medians over the 3·K runs, their quartiles, and the
probability that a random-search run ends below a spotlang run.

    python3 benches/suite/seed_spread.py --cases bbob-f22-d02-b040,bbob-f12-d05-b070 -k 10

Needs what the suite needs (optuna, coco-experiment); spotlang runs two at a time.
"""

import argparse
import concurrent.futures as cf
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
import problems  # noqa: E402
import run as suite  # noqa: E402


def spotlang_run(binary, profile, extra, work, case, inst, seed):
    """Best f - f_opt of one spotlang run at BBOB instance `inst`, tuner seed `seed`."""
    folder = os.path.join(work, f"{case['name']}-i{inst}-s{seed}")
    os.makedirs(folder)
    problem_file = os.path.join(folder, "problem.json")
    with open(problem_file, "w") as fh:
        json.dump(dict(case["problem"], instance=inst), fh)
    spec = os.path.join(folder, "spec.toml")
    with open(spec, "w") as fh:
        fh.write(suite.spec_text(case, seed, profile, sys.executable, problem_file) + "".join(x + "\n" for x in extra))
    out = os.path.join(folder, "run")
    subprocess.run([binary, "run", spec, "--out", out, "--quiet"], cwd=folder, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "journal.jsonl")) as fh:
        ok = [json.loads(line) for line in fh if line.strip()]
    best = min(e["info"]["score"] for e in ok if e["status"] == "ok")
    shutil.rmtree(folder, ignore_errors=True)
    return best


def random_run(case, inst, seed):
    """Best f - f_opt of Optuna's RandomSampler(seed) at instance `inst`, as the suite's peer."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.ERROR)
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=seed))
    best = float("inf")
    for _ in range(case["budget"]):
        trial = study.ask()
        params = {v["name"]: trial.suggest_float(v["name"], v["low"], v["high"]) for v in case["space"]}
        y, score = problems.evaluate(dict(case["problem"], instance=inst), params, inst)
        study.tell(trial, y)
        best = min(best, score)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spotlang", default=os.path.join(REPO, "target", "release", "spotlang"))
    ap.add_argument("--cases", required=True, help="comma-separated BBOB case names")
    ap.add_argument("-k", type=int, default=10, help="tuner seeds per instance")
    ap.add_argument("--profile", default="default", help="spotlang's control.profile (default: default)")
    ap.add_argument("--control", action="append", default=[],
                    help="a line added to the spec's [control] table, e.g. 'model = { target = \"y\" }' (repeatable)")
    args = ap.parse_args()
    cases = {c["name"]: c for c in problems.all_cases()}
    work = tempfile.mkdtemp(prefix="seed-spread-")
    try:
        for name in args.cases.split(","):
            case = cases[name]
            draws = [(i, s) for i in (1, 2, 3) for s in range(1, args.k + 1)]
            with cf.ThreadPoolExecutor(2) as ex:
                sp = list(ex.map(lambda d: spotlang_run(args.spotlang, args.profile, args.control, work, case, *d), draws))
            rd = [random_run(case, *d) for d in draws]
            below = sum(1 for a in sp for b in rd if b < a) / (len(sp) * len(rd))
            q = lambda v: statistics.quantiles(v, n=4)  # noqa: E731
            print(f"{name}: {len(draws)} runs each; spotlang ({args.profile}{'; ' + '; '.join(args.control) if args.control else ''}) median {statistics.median(sp):.4g} "
                  f"(quartiles {q(sp)[0]:.3g} to {q(sp)[2]:.3g}), random median "
                  f"{statistics.median(rd):.4g} (quartiles {q(rd)[0]:.3g} to {q(rd)[2]:.3g}); "
                  f"P(a random run ends below a spotlang run) = {below:.2f}", flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
