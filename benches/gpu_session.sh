#!/usr/bin/env bash
# One call on a GPU machine: validate the GPU against the f64 CPU reference,
# benchmark both engines at the sizes issue 6 names (and enough smaller ones
# to place the crossover), and run the peers that are installed. Everything
# it measures lands in $OUT (or ./gpu-session) as five files, ready for
# BENCHMARKS.md: session.txt (every log, in order), bench_f32.json,
# bench_f64.json, bench_f32_long.json (the largest sizes over more periods)
# and crossover.toml (what `--backend auto` would use there).
#
# The GPU machine may have neither cargo nor a Vulkan loader. Prepare on the
# build machine with benches/device_prepare.sh, which puts a release binary
# and the loader's package in .device/; this script uses them when it finds
# them (FULLCAR=path overrides the binary). With the workplace's device tool:
#
#   benches/device_prepare.sh                       # here, once
#   run  command="bash benches/gpu_session.sh"  carry=[".device"]  timeout_s=540
#
# Each step has its own time limit, so one that hangs costs its limit and
# the others still run. A quick trial (on llvmpipe, say):
#   SIZES=1000,4000 PEER_MEMBERS=2000 LONG_SIZES=4000 LONG_PERIODS=4 RIDE_REALIZATIONS=2 benches/gpu_session.sh
set -uo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
OUT=${OUT:-gpu-session}
SIZES=${SIZES:-256,1000,4096,16000,65536,262144,1048576}
PEER_MEMBERS=${PEER_MEMBERS:-262144}
LONG_SIZES=${LONG_SIZES:-262144,1048576}
LONG_PERIODS=${LONG_PERIODS:-20}
RIDE_REALIZATIONS=${RIDE_REALIZATIONS:-1024}
# One timed run per row keeps the session within its device time (the
# default of three is for shared machines).
REPEAT=${REPEAT:-1}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
log="$OUT/session.txt"
: > "$log"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
# The crossover `fullcar bench` measures for `--backend auto` lands here.
cache=$(mktemp -d)
export FULLCAR_CACHE_DIR="$cache"

# Runs "$@" for at most $limit seconds, its output under a heading in the log.
step() {
  local limit=$1 title=$2
  shift 2
  echo "== $title" >> "$log"
  timeout "$limit" "$@" >> "$log" 2>&1
  local rc=$?
  [ $rc -eq 0 ] || echo "!! $title: exit status $rc" >> "$log"
  echo >> "$log"
  return 0
}

# The Vulkan loader, from the package device_prepare.sh fetched.
ldconfig=$(command -v ldconfig || echo /sbin/ldconfig)
if ! "$ldconfig" -p | grep -q 'libvulkan.so.1'; then
  for deb in .device/debs/*.deb; do
    [ -e "$deb" ] && dpkg -x "$deb" / && echo "unpacked $deb" >> "$log"
  done
  "$ldconfig"
fi
# NVIDIA's driver manifest, where the loader's default folders lack one.
nvidia_icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
if [ -z "${VK_DRIVER_FILES:-}" ] && [ -f "$nvidia_icd" ] \
  && ! ls /usr/share/vulkan/icd.d/nvidia* /etc/vulkan/icd.d/nvidia* >/dev/null 2>&1; then
  export VK_DRIVER_FILES=$nvidia_icd
  echo "VK_DRIVER_FILES=$VK_DRIVER_FILES" >> "$log"
fi

if [ -n "${FULLCAR:-}" ]; then
  bin=$FULLCAR
elif [ -x .device/fullcar ]; then
  bin=$root/.device/fullcar
elif command -v cargo >/dev/null; then
  cargo build --release --quiet >> "$log" 2>&1 || { echo "build failed" >> "$log"; exit 1; }
  bin=$root/target/release/fullcar
else
  echo "no fullcar binary: run benches/device_prepare.sh on the build machine and carry .device" \
    | tee -a "$log"
  exit 1
fi

step 30 "machine" sh -c 'nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm --format=csv; lscpu | head -20'
step 30 "fullcar info" "$bin" info
for precision in f32 f64; do
  step 90 "validate $precision" "$bin" validate --precision "$precision"
done
step 180 "bench f32 (cpu and gpu)" "$bin" bench --members "$SIZES" --periods 2 \
  --repeat "$REPEAT" --json "$OUT/bench_f32.json"
step 90 "bench f64 (gpu)" "$bin" bench --backend gpu --precision f64 --members "$SIZES" \
  --periods 2 --repeat "$REPEAT" --json "$OUT/bench_f64.json"
# Throughput at the largest sizes over more periods: uploading a million
# members' records and reading their results back is a fixed cost per run
# (estimated at about 0.1 s on a 16-core host from the parts timed on 2 cores,
# see BENCHMARKS.md), which two periods of a fast kernel do not amortise.
step 180 "bench f32 (gpu, $LONG_PERIODS periods)" "$bin" bench --backend gpu \
  --members "$LONG_SIZES" --periods "$LONG_PERIODS" --repeat "$REPEAT" \
  --json "$OUT/bench_f32_long.json"
cp "$cache/crossover.toml" "$OUT/" 2>/dev/null || echo "(no crossover saved)" >> "$log"
# Continuation (issue 15): 32 branches, each Newton iteration of all of them
# one f64 GPU ensemble, against the same on the host's CPU.
for b in gpu cpu; do
  step 90 "continue --vary d_n=0.5:2:32 on the $b" sh -c "time '$bin' continue -q --from 3 --to 4.2 \
    --vary d_n=0.5:2:32 --backend $b --out '$(mktemp -d)/vary.csv'"
done
# Ride (issue 17): one ride ensemble (36 speeds x RIDE_REALIZATIONS class C
# realizations, 20 s each, every metric) on the GPU's f64 ride kernel and on
# the host's CPU; the -v line gives each its member-steps/s, to set beside
# the sinusoidal road's f64 rate in bench_f64.json.
for b in gpu cpu; do
  step 120 "ride on the $b" "$bin" ride -v --speed 5:40:36 \
    --realizations "$RIDE_REALIZATIONS" --max-time 20 --settle 0 --tolerance 0 \
    --backend "$b" --out "$(mktemp -d)/ride.csv"
done
cd benches/peers
for peer in jax cupy; do
  if python3 -c "import $peer" 2>/dev/null; then
    step 120 "peer $peer ($PEER_MEMBERS members)" python3 "${peer}_peer.py" "$PEER_MEMBERS" 2
  else
    echo "== peer $peer: not installed" >> "$log"
  fi
done
# fullcar's GPU against each GPU peer at the peers' size, same precision.
step 10 "ratios at $PEER_MEMBERS members" python3 - "$OUT/bench_f32.json" "$log" "$PEER_MEMBERS" <<'PY'
import json, re, sys
rows, log, members = json.load(open(sys.argv[1])), open(sys.argv[2]).read(), int(sys.argv[3])
ours = {r["backend"]: r["member_steps_per_s"] for r in rows if r["members"] == members}
for m in re.finditer(r"^(\w+): \d+ members, .*: ([0-9.e+-]+) member-steps/s \((f32|f64)", log, re.M):
    peer, rate, precision = m.group(1), float(m.group(2)), m.group(3)
    if precision == "f32" and "gpu" in ours:
        print(f"fullcar gpu f32 / {peer} f32 = {ours['gpu'] / rate:.1f}x")
    if precision == "f64" and "cpu" in ours:
        print(f"fullcar cpu f64 / {peer} f64 = {ours['cpu'] / rate:.1f}x")
PY
cat "$log"
