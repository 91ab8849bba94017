#!/usr/bin/env bash
# Runs fullcar and each available peer on the same ensemble (the members of
# `fullcar bench`: same parameters, step grid and periods) and prints the
# ratios. Every peer first checks itself against tests/data's reference
# trajectory. Peers whose Python packages are missing are skipped with a notice
# (the CuPy peer needs an NVIDIA GPU; `python3 cupy_peer.py --host-check` checks
# its kernel source on the CPU). The CuPy ratio is against its f32 kernel.
#
#   benches/peers/compare.sh [MEMBERS] [PERIODS]      (default 2000 2)
set -euo pipefail
cd "$(dirname "$0")"
MEMBERS=${1:-2000}
PERIODS=${2:-2}
FULLCAR=${FULLCAR:-../../target/release/fullcar}
# Mesa's Vulkan loader complains without one; it changes nothing else.
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
if [ ! -x "$FULLCAR" ]; then (cd ../.. && cargo build --release --quiet); fi
json=$(mktemp --suffix .json)
trap 'rm -f "$json"' EXIT

echo "== fullcar bench --members $MEMBERS --periods $PERIODS"
"$FULLCAR" bench --backend all --members "$MEMBERS" --periods "$PERIODS" --json "$json"
rate() { python3 -c "import json,sys; r=[x for x in json.load(open('$json')) if x['backend']=='$1']; print(r[0]['member_steps_per_s'] if r else '')"; }
cpu=$(rate cpu)
gpu=$(rate gpu)

declare -A module=([numba]=numba [numpy]=numpy [scipy]=scipy [jax]=jax [cupy]=cupy)
declare -A package=([numba]=numba [numpy]=numpy [scipy]=scipy [jax]=jax [cupy]=cupy-cuda12x)
for peer in numba numpy scipy jax cupy; do
  if ! python3 -c "import ${module[$peer]}" 2>/dev/null; then
    echo "notice: skipping $peer peer (pip install ${package[$peer]})"
    continue
  fi
  echo "== $peer"
  out=$(python3 "${peer}_peer.py" "$MEMBERS" "$PERIODS")
  echo "$out"
  peer_rate=$(echo "$out" | sed -n 's/.*: \([0-9.e+-]*\) member-steps\/s.*/\1/p' | tail -1)
  python3 - "$peer" "$cpu" "$gpu" "$peer_rate" <<'PY'
import sys
peer, cpu, gpu, rate = sys.argv[1], float(sys.argv[2]), sys.argv[3], float(sys.argv[4])
line = f"ratio: fullcar cpu / {peer} = {cpu / rate:.1f}x"
if gpu:
    line += f", fullcar gpu / {peer} = {float(gpu) / rate:.1f}x"
print(line)
PY
done
