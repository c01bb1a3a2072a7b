"""How much a case's verdict against random search rests on its draws.

The suite runs each BBOB case at instances 1-3 with the tuner's seed equal to the instance:
three draws, whose median decides "at least as good as random". This script draws more: for
each BBOB instance 1-3 and tuner seeds 1..K (the instance fixed), and for the other groups
seeds 1..3K (tuner seed = objective seed, as in the suite), it runs spotlang (the suite's own
spec, under the default profile unless `--profile` names another) and Optuna's RandomSampler
(the suite's `random` peer) with the case's budget, and prints both medians over the 3·K
runs, their quartiles, the probability that a random-search run ends below a spotlang run,
and the two-sided p-value of the Mann-Whitney U test of "neither tends to end below the
other" (normal approximation with the tie correction, as scipy.stats.mannwhitneyu's
asymptotic method without continuity correction): a small p says the two tools' runs differ,
a large one that the draws cannot tell them apart. With more than one case it ends with the
counts per group: spotlang's median at least as good as random's, and the cases where one
tool's runs are significantly better (p < 0.05, the side of the better median).

    python3 benches/suite/seed_spread.py --cases bbob-f22-d02-b040,bbob-f12-d05-b070 -k 10
    python3 benches/suite/seed_spread.py --cases 'bbob,yahpo,classic,mixed' -k 10

`--cases` takes the suite's globs over case names or groups. Needs what the suite needs
(optuna, coco-experiment, yahpo-gym); two runs at a time. The results go to stdout, and
yahpo-gym's request to cite its data, at each load, to stderr.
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
    """The score of one spotlang run at BBOB instance `inst` (None: the suite's rule), tuner
    seed `seed`."""
    rec = suite.run_spotlang("spotlang", args.profile, args.spotlang, sys.executable, work, case,
                             seed, instance=inst, control=args.control)
    return rec["score"]


def random_score(case, inst, seed):
    """The score of one random-search run (in a worker process: Optuna holds the GIL)."""
    return suite.run_peer("random", case, seed, instance=inst)["score"]


def draws_of(case, k):
    """(instance, seed) pairs: BBOB instances 1-3 times seeds 1..k; elsewhere seeds 1..3k."""
    if case["group"] == "bbob":
        return [(i, s) for i in (1, 2, 3) for s in range(1, k + 1)]
    return [(None, s) for s in range(1, 3 * k + 1)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spotlang", default=os.path.join(REPO, "target", "release", "spotlang"))
    ap.add_argument("--cases", required=True, help="comma-separated globs over case names or groups")
    ap.add_argument("-k", type=int, default=10, help="tuner seeds per BBOB instance (3k seeds elsewhere)")
    ap.add_argument("--profile", default="default", help="spotlang's control.profile (default: default)")
    ap.add_argument("--control", action="append", default=[],
                    help="a line added to the spec's [control] table, e.g. 'model = { target = \"y\" }' (repeatable)")
    args = ap.parse_args()
    cases = suite.select(problems.all_cases(), args.cases)
    if not cases:
        ap.error(f"no case matches {args.cases!r}")
    work = tempfile.mkdtemp(prefix="seed-spread-")
    tally = {}
    try:
        with cf.ThreadPoolExecutor(2) as threads, cf.ProcessPoolExecutor(2) as procs:
            for case in cases:
                name, draws = case["name"], draws_of(case, args.k)
                sp = list(threads.map(lambda d: spotlang_score(args, work, case, *d), draws))
                rd = list(procs.map(random_score, [case] * len(draws), *zip(*draws)))
                below = sum(1 for a in sp for b in rd if b < a) / (len(sp) * len(rd))
                p = mann_whitney_p(sp, rd)
                q = lambda v: statistics.quantiles(v, n=4)  # noqa: E731
                print(f"{name}: {len(draws)} runs each; spotlang ({args.profile}{'; ' + '; '.join(args.control) if args.control else ''}) median {statistics.median(sp):.4g} "
                      f"(quartiles {q(sp)[0]:.3g} to {q(sp)[2]:.3g}), random median "
                      f"{statistics.median(rd):.4g} (quartiles {q(rd)[0]:.3g} to {q(rd)[2]:.3g}); "
                      f"P(a random run ends below a spotlang run) = {below:.2f}; "
                      f"Mann-Whitney p = {p:.2g}", flush=True)
                t = tally.setdefault(case["group"], {"cases": 0, "median": 0, "better": 0, "worse": 0, "worse_names": []})
                t["cases"] += 1
                t["median"] += statistics.median(sp) <= statistics.median(rd)
                if p < 0.05:
                    if statistics.median(sp) <= statistics.median(rd):
                        t["better"] += 1
                    else:
                        t["worse"] += 1
                        t["worse_names"].append(name)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if len(cases) > 1:
        print()
        print(f"{'group':<10}{'cases':>6}  {'median <= random':>17}  {'significantly ahead':>20}  {'significantly behind':>21}")
        total = {"cases": 0, "median": 0, "better": 0, "worse": 0, "worse_names": []}
        for g, t in list(tally.items()) + [("all", total)]:
            if g != "all":
                for key in ("cases", "median", "better", "worse"):
                    total[key] += t[key]
                total["worse_names"] += t["worse_names"]
            print(f"{g:<10}{t['cases']:>6}  {t['median']:>17}  {t['better']:>20}  {t['worse']:>21}"
                  + (f"  ({', '.join(t['worse_names'])})" if t["worse_names"] and g != "all" else ""))
        print("(significantly: two-sided Mann-Whitney p < 0.05, on the side of the better median; "
              f"{total['cases']} tests at 0.05 would flag about {0.05 * total['cases']:.0f} by chance "
              "between tools that do not differ)")


if __name__ == "__main__":
    main()
