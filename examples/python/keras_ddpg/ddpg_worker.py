#!/usr/bin/env python3
"""The glue: serves `run_ddpg` through spotlang's worker protocol."""
import os
import sys

# spotlang_worker.py lives one folder up; a copy beside this file works as well.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from spotlang_worker import serve  # noqa: E402
from ddpg_keras import run_ddpg  # noqa: E402

serve(lambda params, seed: run_ddpg(**params, seed=seed, log=print))
