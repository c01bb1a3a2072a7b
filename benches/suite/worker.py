#!/usr/bin/env python3
"""spotlang's JSON-lines worker for the suite: `worker.py PROBLEM_JSON_FILE`.

Serves one problem of problems.py through examples/python/spotlang_worker.py (the protocol of
docs/protocol.md). The reply's `info` carries the point's noise-free score and the seconds the
objective itself took, which the suite subtracts from spotlang's wall time.
"""

import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "..", "examples", "python"))

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import problems  # noqa: E402
from spotlang_worker import serve  # noqa: E402


def main(argv):
    if len(argv) != 2:
        print("usage: worker.py PROBLEM_JSON_FILE", file=sys.stderr)
        return 2
    with open(argv[1]) as fh:
        problem = json.load(fh)

    def objective(params, seed):
        t0 = time.perf_counter()
        y, score = problems.evaluate(problem, params, seed)
        info = {"score": score, "objective_s": time.perf_counter() - t0}
        # this process's CPU seconds so far (imports included), so that the suite can take
        # the workers' share out of spotlang's CPU time
        info["worker_cpu_s"] = time.process_time()
        info["worker_pid"] = os.getpid()
        return y, info

    serve(objective)
    # Exit without the interpreter's teardown: its CPU time (about 0.25 s with onnxruntime
    # loaded, on a 2-core EPYC) comes after the last reply, where no `worker_cpu_s` can
    # report it, so the suite would count it as spotlang's.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
