#!/usr/bin/env bash
# spotlang's DDPG training steps and the same steps in PyTorch (torch_ddpg.py) and, where
# KERAS_PYTHON is set, in Keras (keras_ddpg.py), back to back in one run, so that the speed
# ratios are measured under one machine load. Not part of CI.
#
# Usage, from anywhere inside the repository:
#   benches/baselines/ddpg_side_by_side.sh [--quick]
# Environment:
#   PYTHON           a Python with torch (default: python3 on PATH; without torch, PyTorch is skipped)
#   KERAS_PYTHON     a Python with TensorFlow (tensorflow-cpu); unset: Keras is skipped
#   SPOTLANG_KERNEL  the kernel path to time (avx512, avx2, portable; default: the CPU's best)
#   OUT_DIR          where the outputs go; default target/side_by_side/ddpg-<date-time>
set -euo pipefail

cd "$(git -C "$(dirname "$0")" rev-parse --show-toplevel)"
PY="${PYTHON:-python3}"
OUT="${OUT_DIR:-target/side_by_side/ddpg-$(date +%Y%m%d-%H%M%S)}"
QUICK=()
if [[ "${1:-}" == "--quick" ]]; then QUICK=(--quick); fi
mkdir -p "$OUT"
{
    echo "date: $(date -Is)"
    echo "commit: $(git rev-parse --short HEAD)$(git diff --quiet HEAD -- src benches || echo ' (modified)')"
    echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(nproc --all) cores"
    echo "SPOTLANG_KERNEL: ${SPOTLANG_KERNEL:-(unset)}"
    echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
} > "$OUT/env.txt"
cargo bench --bench ddpg --no-run
echo "== spotlang: cargo bench --bench ddpg -- steps" >&2
cargo bench --bench ddpg -- steps | tee "$OUT/rust.txt"
echo "load after Rust: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$OUT/env.txt"
PEERS=()
if "$PY" -c "import torch" 2>/dev/null; then
    echo "== torch: $PY benches/baselines/torch_ddpg.py ${QUICK[*]}" >&2
    OMP_NUM_THREADS=1 "$PY" benches/baselines/torch_ddpg.py "${QUICK[@]}" | tee "$OUT/torch.txt"
    echo "load after torch: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$OUT/env.txt"
    PEERS+=("$OUT/torch.txt")
else
    # PyTorch's CPU wheels come from its own index, which not every machine reaches.
    echo "== torch: not importable by $PY, skipped" >&2
    echo "torch: not importable by $PY, skipped" >> "$OUT/env.txt"
fi
if [[ -n "${KERAS_PYTHON:-}" ]]; then
    echo "== keras: $KERAS_PYTHON benches/baselines/keras_ddpg.py ${QUICK[*]}" >&2
    OMP_NUM_THREADS=1 "$KERAS_PYTHON" benches/baselines/keras_ddpg.py "${QUICK[@]}" \
        | tee "$OUT/keras.txt"
    echo "load after keras: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$OUT/env.txt"
    PEERS+=("$OUT/keras.txt")
fi
# s/episode ratios (peer best / spotlang best) per H and activation.
"$PY" - "$OUT/rust.txt" "${PEERS[@]}" <<'PY' | tee "$OUT/ratio.txt"
import re, sys
def table(path):
    rows = {}
    for line in open(path):
        m = re.match(r"^(\d+)\s+(relu|swish)\s+([0-9.]+)", line)
        if m:
            rows[(int(m.group(1)), m.group(2))] = float(m.group(3))
    return rows
rust = table(sys.argv[1])
peers = [(p.rsplit("/", 1)[-1].removesuffix(".txt"), table(p)) for p in sys.argv[2:]]
print("H    act     spotlang s" + "".join(f"  {name:>8} s  {name} / spotlang" for name, _ in peers))
for key in sorted(rust):
    cells = ""
    for name, peer in peers:
        if key in peer:
            cells += f"  {peer[key]:10.4f}  {peer[key] / rust[key]:{len(name) + 11}.1f}x"
    print(f"{key[0]:<4} {key[1]:<7} {rust[key]:9.4f}{cells}")
PY
cat "$OUT/env.txt"
