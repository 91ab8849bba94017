#!/usr/bin/env bash
# How well the analyses feed the engine (issue "Feed the engine"): the main
# job and the commands at their defaults, timed side by side in one run on
# this machine, with the engine's own rate beside them. Usage:
#   benches/feed.sh [BINARY]      (default: target/release/fullcar)
# Each line: what ran, its wall time in seconds. reproduce's own summary
# (summary.txt, "Run time") splits its time by figure.
. "$(dirname "$0")/prelude.sh"
timed() {
  local what="$1"; shift
  local t0; t0=$(date +%s.%N)
  "$@" > "$out/log" 2>&1 || { echo "$what failed:"; tail -5 "$out/log"; exit 1; }
  printf '%-45s %7.1f s\n' "$what" "$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')"
}
"$bin" bench --backend cpu --members 16000 --periods 4 2>/dev/null | grep -E '^cpu ' | tail -1
timed "reproduce (windowed sweeps)" "$bin" reproduce --backend cpu -q --out "$out/r"
grep 'Run time' "$out/r/summary.txt"
timed "reproduce --serial" "$bin" reproduce --backend cpu -q --serial --out "$out/s"
grep 'Run time' "$out/s/summary.txt"
timed "sweep (defaults)" "$bin" sweep --backend cpu -q --out "$out/sweep.csv"
timed "sweep --serial (defaults)" "$bin" sweep --backend cpu -q --serial --out "$out/sweep_s.csv"
timed "chaos-map (defaults)" "$bin" chaos-map --backend cpu -q --out "$out/chaos.csv"
timed "basin (defaults)" "$bin" basin --backend cpu -q --out "$out/basin.csv"
timed "sensitivity (defaults)" "$bin" sensitivity --backend cpu -q --out "$out/sens.csv"
timed "continue 0.01-15 Hz" "$bin" continue --from 0.01 --to 15 --transient 20 --ds-max 0.05 --max-points 5000 -q --out "$out/branch.csv"
