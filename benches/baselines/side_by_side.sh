#!/usr/bin/env bash
# spotlang's Kriging bench and spotpython's Kriging on the same problem, back to back in one
# run, so that the speed ratio is measured under one machine load (a ratio is only meaningful
# when both sides ran in one run). Not part of CI.
#
# Usage, from anywhere inside the repository:
#   benches/baselines/side_by_side.sh [--quick]
# Environment:
#   SPOTPY_PYTHON  the Python of a venv with spotpython 0.36.2 and numpy 2.3.5 (see the
#                  docstring of spotpython_kriging.py); default ../venv-spotpy/bin/python,
#                  relative to the repository root
#   OUT_DIR        where the outputs go; default target/side_by_side/<date-time>
#   KERNELS        the kernel paths to time, e.g. "default avx2" (SPOTLANG_KERNEL values;
#                  default: "default", the CPU's best path)
#   SPOTPY_ARGS    extra arguments for spotpython_kriging.py, e.g. "--sizes 150 --reps 1"
# Writes rust-<path>.txt (cargo bench's stdout), python.txt (the Python script's table and the
# comparison) and env.txt (versions, CPU, load) into OUT_DIR and prints the comparison.
# --quick runs one repetition on both sides.
set -euo pipefail

cd "$(git -C "$(dirname "$0")" rev-parse --show-toplevel)"
PY="${SPOTPY_PYTHON:-../venv-spotpy/bin/python}"
OUT="${OUT_DIR:-target/side_by_side/$(date +%Y%m%d-%H%M%S)}"
QUICK=()
if [[ "${1:-}" == "--quick" ]]; then QUICK=(--quick); fi
mkdir -p "$OUT"

{
    echo "date: $(date -Is)"
    echo "commit: $(git rev-parse --short HEAD)$(git diff --quiet HEAD -- src benches || echo ' (modified)')"
    echo "rustc: $(rustc --version)"
    echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(nproc --all) cores"
    echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
} > "$OUT/env.txt"

# Build first, so compilation is not part of the measured run's load.
cargo bench --bench kriging --no-run
# One Rust run per kernel path in KERNELS (SPOTLANG_KERNEL values; "default" = the CPU's best).
RUST=()
for k in ${KERNELS:-default}; do
    echo "== spotlang ($k): cargo bench --bench kriging ${QUICK[*]}" >&2
    if [[ "$k" == default ]]; then
        env -u SPOTLANG_KERNEL cargo bench --bench kriging -- "${QUICK[@]}" | tee "$OUT/rust-$k.txt"
    else
        SPOTLANG_KERNEL="$k" cargo bench --bench kriging -- "${QUICK[@]}" | tee "$OUT/rust-$k.txt"
    fi
    echo "load after Rust ($k): $(cut -d' ' -f1-3 /proc/loadavg)" >> "$OUT/env.txt"
    RUST+=(--rust-output "$OUT/rust-$k.txt")
done

# One BLAS thread for numpy/scipy, as the reference figures were taken.
# SPOTPY_ARGS: extra arguments for the Python script (e.g. "--sizes 150 --reps 1").
echo "== spotpython: $PY benches/baselines/spotpython_kriging.py ${QUICK[*]} ${SPOTPY_ARGS:-}" >&2
# shellcheck disable=SC2086 # SPOTPY_ARGS is a list of words
OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 \
    "$PY" benches/baselines/spotpython_kriging.py "${QUICK[@]}" ${SPOTPY_ARGS:-} "${RUST[@]}" \
    | tee "$OUT/python.txt"
echo "load after Python: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$OUT/env.txt"
cat "$OUT/env.txt"
echo "outputs in $OUT" >&2
