#!/usr/bin/env bash
# One call on a GPU machine: build, validate the GPU against the f64 CPU
# reference, benchmark both engines at the sizes issue 6 names, and run the
# GPU peers that are installed. Everything it measures goes to $OUT (or
# ./gpu-session) as text and JSON, ready for BENCHMARKS.md.
#
#   benches/gpu_session.sh            (about 5 minutes on a 16-core H100 host)
#   SIZES=1000,4000 PEER_MEMBERS=2000 benches/gpu_session.sh    (a quick trial)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-gpu-session}
SIZES=${SIZES:-1000,16000,262144,1048576}
PEER_MEMBERS=${PEER_MEMBERS:-262144}
# One timed run per row keeps the session within its device time (the
# default of three is for shared machines).
REPEAT=${REPEAT:-1}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
# The crossover `fullcar bench` measures for `--backend auto` lands here too.
export FULLCAR_CACHE_DIR="$OUT/cache"
{ nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv || true; lscpu | head -20; } \
  > "$OUT/machine.txt" 2>&1
cargo build --release --quiet
bin=target/release/fullcar
"$bin" info > "$OUT/info.txt" 2>&1
for precision in f32 f64; do
  "$bin" validate --precision "$precision" > "$OUT/validate_$precision.txt" 2>&1 \
    || echo "validate $precision failed (see $OUT/validate_$precision.txt)"
done
"$bin" bench --members "$SIZES" --periods 2 --repeat "$REPEAT" \
  --json "$OUT/bench_f32.json" \
  > "$OUT/bench_f32.txt" 2>&1
"$bin" bench --backend gpu --precision f64 --members "$SIZES" --periods 2 \
  --repeat "$REPEAT" --json "$OUT/bench_f64.json" > "$OUT/bench_f64.txt" 2>&1 || true
cd benches/peers
for peer in jax cupy; do
  if python3 -c "import $peer" 2>/dev/null; then
    python3 "${peer}_peer.py" "$PEER_MEMBERS" 2 > "$OUT/peer_$peer.txt" 2>&1 || true
  else
    echo "not installed" > "$OUT/peer_$peer.txt"
  fi
done
cd ../..
tail -n +1 "$OUT"/*.txt
