#!/usr/bin/env bash
# spotlang's DDPG training steps and the same steps in PyTorch (torch_ddpg.py), back to back in
# one run, so that the speed ratio is measured under one machine load. Not part of CI.
#
# Usage, from anywhere inside the repository:
#   benches/baselines/ddpg_side_by_side.sh [--quick]
# Environment:
#   PYTHON           a Python with torch (default: python3 on PATH)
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
echo "== torch: $PY benches/baselines/torch_ddpg.py ${QUICK[*]}" >&2
OMP_NUM_THREADS=1 "$PY" benches/baselines/torch_ddpg.py "${QUICK[@]}" | tee "$OUT/torch.txt"
echo "load after torch: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$OUT/env.txt"
# s/episode ratios (torch best / spotlang best) per H and activation.
"$PY" - "$OUT/rust.txt" "$OUT/torch.txt" <<'PY' | tee "$OUT/ratio.txt"
import re, sys
def table(path):
    rows = {}
    for line in open(path):
        m = re.match(r"^(\d+)\s+(relu|swish)\s+([0-9.]+)", line)
        if m:
            rows[(int(m.group(1)), m.group(2))] = float(m.group(3))
    return rows
rust, torch = table(sys.argv[1]), table(sys.argv[2])
print("H    act     spotlang s  torch s   torch / spotlang")
for key in sorted(rust):
    if key in torch:
        print(f"{key[0]:<4} {key[1]:<7} {rust[key]:9.4f}  {torch[key]:7.4f}  {torch[key] / rust[key]:8.1f}x")
PY
cat "$OUT/env.txt"
