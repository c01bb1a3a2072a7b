#!/usr/bin/env python3
"""Expected wall time of an experiment on W workers, from the journal of a finished run.

    python3 scripts/cluster-estimate.py RUN/journal.jsonl [--workers 1 8 32 150]
        [--startup 0.4] [--per-request 0.002] [--tuner 20]

Each evaluation keeps the seconds the journal recorded for it. The initial design (iteration
0) and the validation are fully parallel; each later iteration (replicates x batch rows) can
use at most as many workers as it has rows and must wait for its slowest row, and the tuner
(Kriging fit and infill search, `--tuner` seconds over the whole run) runs between
iterations. Rows are given to the first free worker in journal order (the executor's order).
Every worker pays `--startup` once and `--per-request` per evaluation.
"""
import argparse
import heapq
import json
from collections import defaultdict


def batch_wall(durations, workers, per_request):
    free = [0.0] * min(workers, max(1, len(durations)))
    heapq.heapify(free)
    for d in durations:
        t = heapq.heappop(free)
        heapq.heappush(free, t + d + per_request)
    return max(free)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("journal")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 8, 32, 150])
    ap.add_argument("--startup", type=float, default=0.4)
    ap.add_argument("--per-request", type=float, default=0.002)
    ap.add_argument("--tuner", type=float, default=20.0)
    a = ap.parse_args()
    recs = [json.loads(l) for l in open(a.journal) if l.strip()]
    tune = defaultdict(list)
    validation = []
    for r in sorted(recs, key=lambda r: (r["phase"], r["eval"])):
        if r["phase"] == "tune":
            tune[r["iteration"]].append(r["seconds"])
        else:
            validation.append(r["seconds"])
    total = sum(r["seconds"] for r in recs)
    print(f"{len(recs)} evaluations, {total:.0f} s of objective time; "
          f"{len(tune) - 1} sequential iterations of up to "
          f"{max(len(v) for k, v in tune.items() if k > 0)} rows")
    print("workers | initial design | sequential | validation | total (incl. tuner, start-up)")
    for w in a.workers:
        design = batch_wall(tune[0], w, a.per_request)
        seq = sum(batch_wall(tune[k], w, a.per_request) for k in tune if k > 0)
        val = batch_wall(validation, w, a.per_request) if validation else 0.0
        whole = design + seq + val + a.tuner + a.startup
        print(f"{w:7d} | {design:8.0f} s | {seq:8.0f} s | {val:6.0f} s | "
              f"{whole:6.0f} s = {whole / 60:.1f} min")


if __name__ == "__main__":
    main()
