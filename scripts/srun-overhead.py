#!/usr/bin/env python3
"""Measures what an `srun` worker costs per evaluation: the start-up (from starting the
process to its first reply) and the round trip of later requests, for any worker command.

    python3 scripts/srun-overhead.py [--requests N] [--starts K] -- srun --quiet -n1 -c1 spotlang worker sphere
    python3 scripts/srun-overhead.py -- spotlang worker sphere          # the same, without Slurm

Requests are `sphere` calls on two numeric parameters (`x1`, `x2`), which any built-in test
function and most toy workers accept; the objective's own time is part of the figure (for
`sphere` it is far below a microsecond). Prints the median and 90th percentile.
"""
import argparse
import json
import statistics
import subprocess
import time


def one_worker(cmd, requests):
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)
    times = []
    for i in range(requests + 1):
        req = {"id": i + 1, "params": {"x1": 0.5 + i * 1e-3, "x2": -1.0}, "seed": 1}
        t = time.perf_counter()
        p.stdin.write(json.dumps(req) + "\n")
        p.stdin.flush()
        reply = json.loads(p.stdout.readline())
        assert reply["id"] == i + 1, reply
        if i == 0:
            startup = time.perf_counter() - t0
        else:
            times.append(time.perf_counter() - t)
    p.stdin.close()
    p.wait()
    return startup, times


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--requests", type=int, default=1000)
    ap.add_argument("--starts", type=int, default=5)
    ap.add_argument("cmd", nargs=argparse.REMAINDER)
    a = ap.parse_args()
    cmd = a.cmd[1:] if a.cmd[:1] == ["--"] else a.cmd
    starts, per = [], []
    for _ in range(a.starts):
        s, t = one_worker(cmd, a.requests)
        starts.append(s)
        per.extend(t)
    q = lambda v, f: sorted(v)[min(len(v) - 1, int(f * len(v)))]
    print(f"command: {' '.join(cmd)}")
    print(f"start-up to first reply: median {statistics.median(starts) * 1e3:.0f} ms, "
          f"max {max(starts) * 1e3:.0f} ms ({a.starts} starts)")
    print(f"per request after start-up: median {statistics.median(per) * 1e3:.3f} ms, "
          f"p90 {q(per, 0.9) * 1e3:.3f} ms ({len(per)} requests)")


if __name__ == "__main__":
    main()
