"""How much a case's verdict against random search rests on its three draws.

The suite runs each BBOB case at instances 1-3 with the tuner's seed equal to the instance:
three draws, whose median decides "at least as good as random". This script draws more: for
each instance 1-3 and tuner seeds 1..K (the instance fixed), it runs spotlang (the suite's own
spec, under the default profile unless `--profile` names another) and Optuna's RandomSampler (the suite's `random` peer) with
the case's budget, and prints both medians over the 3·K runs, their quartiles, the
probability that a random-search run ends below a spotlang run, and the two-sided p-value of
the Mann-Whitney U test of "neither tends to end below the other" (normal approximation with
the tie correction, as scipy.stats.mannwhitneyu's asymptotic method without continuity
correction): a small p says the two tools' runs differ, a large one that the draws cannot tell
them apart.

    python3 benches/suite/seed_spread.py --cases bbob-f22-d02-b040,bbob-f12-d05-b070 -k 10

Needs what the suite needs (optuna, coco-experiment); spotlang runs two at a time.
"""

import argparse
import concurrent.futures as cf
import math
import os
import shutil
import statistics
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
import problems  # noqa: E402
import run as suite  # noqa: E402


def mann_whitney_p(a, b):
    """Two-sided p-value of the Mann-Whitney U test of samples `a` and `b` (normal
    approximation, tie-corrected variance, no continuity correction)."""
    pooled = sorted((v, k) for k, s in enumerate((a, b)) for v in s)
    n1, n2 = len(a), len(b)
    n = n1 + n2
    ranks, ties, i = [0.0] * n, 0.0, 0
    while i < n:
        j = i
        while j + 1 < n and pooled[j + 1][0] == pooled[i][0]:
            j += 1
        for t in range(i, j + 1):
            ranks[t] = (i + j) / 2 + 1
        ties += (j - i + 1) ** 3 - (j - i + 1)
        i = j + 1
    r1 = sum(r for r, (_, k) in zip(ranks, pooled) if k == 0)
    u = r1 - n1 * (n1 + 1) / 2
    var = n1 * n2 / 12 * ((n + 1) - ties / (n * (n - 1)))
    if var <= 0:
        return 1.0
    z = (u - n1 * n2 / 2) / math.sqrt(var)
    return math.erfc(abs(z) / math.sqrt(2))


def spotlang_score(args, work, case, inst, seed):
    """The score of one spotlang run at BBOB instance `inst`, tuner seed `seed`."""
    rec = suite.run_spotlang("spotlang", args.profile, args.spotlang, sys.executable, work, case,
                             seed, instance=inst, control=args.control)
    return rec["score"]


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
                sp = list(ex.map(lambda d: spotlang_score(args, work, case, *d), draws))
            rd = [suite.run_peer("random", case, seed, instance=inst)["score"] for inst, seed in draws]
            below = sum(1 for a in sp for b in rd if b < a) / (len(sp) * len(rd))
            q = lambda v: statistics.quantiles(v, n=4)  # noqa: E731
            print(f"{name}: {len(draws)} runs each; spotlang ({args.profile}{'; ' + '; '.join(args.control) if args.control else ''}) median {statistics.median(sp):.4g} "
                  f"(quartiles {q(sp)[0]:.3g} to {q(sp)[2]:.3g}), random median "
                  f"{statistics.median(rd):.4g} (quartiles {q(rd)[0]:.3g} to {q(rd)[2]:.3g}); "
                  f"P(a random run ends below a spotlang run) = {below:.2f}; "
                  f"Mann-Whitney p = {mann_whitney_p(sp, rd):.2g}", flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
