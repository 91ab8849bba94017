#!/usr/bin/env bash
# Times continuation (issue 15): the paper's period-1 branch over 0.01-15 Hz
# on the f64 reference (exact monodromy), and 32 branches over D_N at once
# (`continue --vary`, each Newton iteration of all branches one ensemble,
# monodromy by central differences) against the same 32 continued one after
# another. Usage: benches/continuation.sh [BACKEND] (cpu, the default, or gpu).
set -euo pipefail
cd "$(dirname "$0")/.."
backend="${1:-cpu}"
bin=./target/release/fullcar
[ -x "$bin" ] || cargo build --release
out="$(mktemp -d)"
since() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }
seconds() { local t0; t0=$(date +%s.%N); "$@" >/dev/null 2>&1; since "$t0"; }

full=$(seconds "$bin" continue -q --from 0.01 --to 15 --transient 20 --out "$out/full.csv")
points=$(($(wc -l < "$out/full.csv") - 1))
echo "period-1 branch 0.01-15 Hz (exact monodromy, 1 thread): ${full} s, ${points} points"

vary="d_n=0.5:2:32"
batched=$(seconds "$bin" continue -q --from 3 --to 4.2 --vary "$vary" --backend "$backend" --out "$out/vary.csv")
echo "32 branches 3-4.2 Hz over $vary, batched on $backend: ${batched} s"

t0=$(date +%s.%N)
for v in $(awk 'BEGIN { for (i = 0; i < 32; i++) printf "%.12g ", 0.5 + 1.5 * i / 31 }'); do
  "$bin" -q --set "d_n=$v" continue --from 3 --to 4.2 --out "$out/one.csv" >/dev/null 2>&1 || true
done
echo "the same 32 one after another (exact monodromy, 1 thread): $(since "$t0") s"
rm -rf "$out"
