#!/usr/bin/env bash
# The README's two commands timed on a fresh clone of this repository (its
# own target folder; crates already in ~/.cargo are not downloaded again):
# the release build `cargo run --release -- reproduce` starts with, then the
# README's test command, then .ci/run's other steps if asked (`--ci`).
# Prints one line per step with its wall time and the machine's CPU.
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
git clone -q "$src" "$work/fullcar"
cd "$work/fullcar"
cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
echo "machine: $(nproc) cores, $cpu"
timed() {
  local what="$1"; shift
  local t0=$(date +%s)
  "$@" > "$work/$what.log" 2>&1 || { echo "$what failed:"; tail -20 "$work/$what.log"; exit 1; }
  echo "$what: $(( $(date +%s) - t0 )) s"
}
export WGPU_BACKEND="${WGPU_BACKEND:-vulkan}" XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
timed "cargo build --release (the build part of cargo run --release -- reproduce)" cargo build --release
timed "cargo test --release (build and run)" cargo test --release
if [ "${1:-}" = "--ci" ]; then
  timed ".ci/run" bash .ci/run
  tail -1 "$work/.ci_run.log" 2>/dev/null || true
fi
