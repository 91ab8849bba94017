#!/usr/bin/env bash
# Runs fullcar and each available peer on the same ensemble (the members of
# `fullcar bench`: same parameters, step grid and periods) and prints the
# ratios. Every peer first checks itself against tests/data's reference
# trajectory. Peers whose Python packages are missing are skipped with a notice
# (the CuPy peer needs an NVIDIA GPU; `python3 cupy_peer.py --host-check` checks
# its kernel source on the CPU). The JAX and CuPy peers time f64 and f32; the
# CPU engine (f64) is compared with their f64 rate, the GPU engine with the
# rate in its own precision.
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
rate() { python3 -c "import json,sys; r=[x for x in json.load(open('$json')) if x['backend']=='$1']; print(r[0]['$2'] if r else '')"; }
cpu=$(rate cpu member_steps_per_s)
gpu=$(rate gpu member_steps_per_s)
gpu_precision=$(rate gpu precision)

# A peer's rate in the precision named (lines without one are f64).
peer_rate() {
  if [ "$1" = f32 ]; then grep '(f32' || true; else grep -v '(f32' || true; fi \
    | sed -n 's/.*: \([0-9.e+-]*\) member-steps\/s.*/\1/p' | tail -1
}

declare -A module=([numba]=numba [numpy]=numpy [scipy]=scipy [jax]=jax [cupy]=cupy)
declare -A package=([numba]=numba [numpy]=numpy [scipy]=scipy [jax]=jax [cupy]=cupy-cuda13x)
for peer in numba numpy scipy jax cupy; do
  if ! python3 -c "import ${module[$peer]}" 2>/dev/null; then
    echo "notice: skipping $peer peer (pip install ${package[$peer]})"
    continue
  fi
  echo "== $peer"
  out=$(python3 "${peer}_peer.py" "$MEMBERS" "$PERIODS")
  echo "$out"
  f64=$(echo "$out" | peer_rate f64)
  f32=$(echo "$out" | peer_rate f32)
  python3 - "$peer" "$cpu" "$gpu" "$gpu_precision" "$f64" "$f32" <<'PY'
import sys
peer, cpu, gpu, gpu_precision, f64, f32 = sys.argv[1:]
# Each engine against the peer in its own precision where the peer has it.
line = f"ratio: fullcar cpu (f64) / {peer} f64 = {float(cpu) / float(f64):.1f}x"
if gpu:
    theirs = f32 if gpu_precision == "f32" and f32 else f64
    name = "f32" if theirs == f32 else "f64"
    line += f", fullcar gpu ({gpu_precision}) / {peer} {name} = {float(gpu) / float(theirs):.1f}x"
print(line)
PY
done
