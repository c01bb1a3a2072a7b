#!/usr/bin/env python3
"""Turn a Python function into a spotlang worker (standard library only).

    from spotlang_worker import serve

    def objective(params, seed):        # params: dict of natural-scale values
        return train(**params, seed=seed)   # smaller is better

    serve(objective)

or, without writing any glue file, from the spec:

    command = ["python3", "spotlang_worker.py", "train:objective"]

which imports the module ``train`` (found beside the spec, the worker's working directory)
and serves its function ``objective``.

The function may return a number, a ``(y, info)`` pair, or a dict ``{"y": …, "info": {…}}``;
``info`` is kept in spotlang's journal (numpy values become lists and numbers, NaN becomes
null, other unknown objects their ``str``). An exception becomes an
error reply (the traceback goes to stderr, i.e. the run's ``logs/``), and so does a NaN or
infinite value, so a failed evaluation never stops the worker.

While the function runs, everything printed to stdout, by Python code or by C libraries
writing to file descriptor 1, goes to stderr instead: only protocol lines reach spotlang.
Before each call Python's ``random`` module (and numpy's global generator, if numpy was already
imported) is seeded with the request's seed; seed anything else yourself (e.g.
``keras.utils.set_random_seed(seed)``).

The same file serves both modes: in ``per-eval`` mode spotlang closes stdin after one request
and the loop ends after answering it. See docs/protocol.md for the protocol itself.
"""

import importlib
import json
import math
import os
import random
import sys
import threading
import time
import traceback

__all__ = ["serve"]


def _protocol_channel():
    """Keep the real stdout for protocol lines and point fd 1 and sys.stdout at stderr."""
    sys.stdout.flush()
    proto = os.fdopen(os.dup(1), "w", encoding="utf-8", buffering=1)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    return proto


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _exit_with_parent():
    """Exit when spotlang dies (e.g. Ctrl-C): workers run in their own process group, so the
    terminal's signal does not reach them, and a long evaluation would otherwise run on.
    spotlang exports its pid as SPOTLANG_PID, which also covers a shell wrapper in between."""
    try:
        watched = int(os.environ["SPOTLANG_PID"])
    except (KeyError, ValueError):
        watched = os.getppid()

    def watch():
        while _alive(watched):
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, name="spotlang-parent-watch", daemon=True).start()


def _seed_everything(seed):
    random.seed(seed)
    np = sys.modules.get("numpy")
    if np is not None:
        np.random.seed(seed % 2**32)


def _split(result):
    """(y, info) from whatever the function returned."""
    if isinstance(result, dict):
        return result["y"], result.get("info")
    if isinstance(result, tuple) and len(result) == 2:
        return result
    return result, None


def _jsonable(v):
    """info as JSON: numpy values via tolist(), NaN and infinities as null, tuples and sets as
    lists, anything else unknown as its str(), so odd info never costs an evaluation."""
    if hasattr(v, "tolist") and not isinstance(v, (str, bytes)):
        v = v.tolist()
    if v is None or isinstance(v, (bool, int, str)):
        return v
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, set, frozenset)):
        return [_jsonable(x) for x in v]
    return str(v)


def _answer(f, req):
    rid = req["id"]
    try:
        _seed_everything(req["seed"])
        y, info = _split(f(req["params"], req["seed"]))
        y = float(y)
        if not math.isfinite(y):
            return {"id": rid, "error": f"the objective returned {y}"}
        reply = {"id": rid, "y": y}
        if info is not None:
            reply["info"] = _jsonable(info)
        return reply
    except Exception as exc:  # any failure of the user's code is an error reply
        traceback.print_exc(file=sys.stderr)
        sys.stderr.flush()
        return {"id": rid, "error": f"{type(exc).__name__}: {exc}"}


def serve(f, stdin=None):
    """Answer spotlang requests with ``f(params, seed)`` until stdin ends."""
    proto = _protocol_channel()
    _exit_with_parent()
    stdin = stdin if stdin is not None else sys.stdin
    for line in stdin:
        if not line.strip():
            continue
        try:
            req = json.loads(line)
            req["id"], req["params"], req["seed"]  # every request has these three keys
        except (ValueError, KeyError, TypeError) as exc:
            print(f"spotlang_worker: unreadable request {line[:200]!r}: {exc}", file=sys.stderr)
            sys.exit(2)
        reply = _answer(f, req)
        proto.write(json.dumps(reply, allow_nan=False) + "\n")
        proto.flush()


def _main(argv):
    if len(argv) != 2 or ":" not in argv[1]:
        print("usage: spotlang_worker.py MODULE:FUNCTION", file=sys.stderr)
        return 2
    module, _, name = argv[1].partition(":")
    sys.path.insert(0, os.getcwd())
    f = getattr(importlib.import_module(module), name)
    try:
        serve(f)
    except KeyboardInterrupt:
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv))
