"""Tuner time per proposal, spotlang against Optuna's GP, with the two tools' runs alternated.

The suite runs its cheap cases first over all tools, so spotlang's runs of a case come
minutes before Optuna's; on a machine whose speed moves within minutes (shared cloud cores)
that biases the ratio either way. This script runs, for each selected case and seed, one
spotlang run (the suite's spec, default profile) and then one Optuna GPSampler run, one at a
time, and prints per case the medians over the seeds of the tuner's CPU time per proposal
(as the suite measures it) and their ratio, with each pair's ratio:

    python3 benches/suite/time_interleaved.py --cases 'bbob-f05-d10-*,rosenbrock6*'

Needs what the suite needs, torch included.
"""

import argparse
import os
import statistics
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
import problems  # noqa: E402
import run as suite  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spotlang", default=os.path.join(REPO, "target", "release", "spotlang"))
    ap.add_argument("--cases", required=True, help="comma-separated globs over case names or groups")
    args = ap.parse_args()
    cases = suite.select(problems.all_cases(), args.cases)
    if not cases:
        ap.error(f"no case matches {args.cases!r}")
    work = tempfile.mkdtemp(prefix="time-interleaved-")
    print(f"{'case':<28} {'seeds':>5} {'spotlang ms':>12} {'optuna-gp ms':>13} {'ratio':>7}  pairs")
    for case in cases:
        pairs = []
        for seed in case["seeds"]:
            a = suite.run_spotlang("spotlang-default", "default", args.spotlang, sys.executable, work, case, seed)
            b = suite.run_peer("optuna-gp", case, seed)
            pairs.append((a["tuner_cpu_s_per_trial"], b["tuner_cpu_s_per_trial"]))
        sp = statistics.median(p[0] for p in pairs)
        og = statistics.median(p[1] for p in pairs)
        print(f"{case['name']:<28} {len(pairs):>5} {sp * 1e3:>12.2f} {og * 1e3:>13.2f} {sp / og:>7.3f}  "
              + " ".join(f"{p[0] / p[1]:.3f}" for p in pairs), flush=True)


if __name__ == "__main__":
    main()
