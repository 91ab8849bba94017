#!/usr/bin/env bash
# The honest clock (issue "Feed the engine", item 5): runs settling commands
# at their defaults with stderr piped (progress as lines, one a second),
# stamps each line, and compares the time left each line said with the time
# that actually remained — at a quarter of the run, and at the first line
# after the first points were decided. Usage:
#   benches/eta.sh [BINARY]      (default: target/release/fullcar)
. "$(dirname "$0")/prelude.sh"
clock() {
  local what="$1"; shift
  "$@" --progress-every 1 2>&1 >/dev/null | while IFS= read -r l; do
    echo "$(date +%s.%N) $l"
  done > "$out/$what.log"
  python3 - "$what" "$out/$what.log" <<'PY'
import re, sys
what, path = sys.argv[1], sys.argv[2]
rows = [l.split(' ', 1) for l in open(path) if ' ' in l]
t0, t1 = float(rows[0][0]), float(rows[-1][0])
unit = {'d': 86400, 'h': 3600, 'm': 60, 's': 1, 'ms': 1e-3}
def secs(text):
    return sum(float(n) * unit[u] for n, u in re.findall(r'(\d+)(ms|d|h|m|s)', text))
said = []
for t, line in rows:
    m = re.search(r'eta (.+?) \(from the work left\)', line)
    if m:
        parts = m.group(1).split(' to ')
        said.append((float(t) - t0, [secs(p) for p in parts], line))
if not said:
    print(f"{what}: no progress line"); sys.exit()
total = t1 - t0
def judge(label, pick):
    at, eta, line = pick
    left = total - at
    lo, hi = eta[0], eta[-1]
    inside = lo <= left <= hi if len(eta) > 1 else abs(lo - left) <= 0.5 * left
    shown = f"{lo:.0f}-{hi:.0f} s" if len(eta) > 1 else f"{lo:.0f} s"
    verdict = ("within the range" if inside else "outside the range") if len(eta) > 1 else \
              ("within ±50 %" if inside else "off by more than 50 %")
    print(f"{what}: {label} ({at:.0f} s of {total:.0f} s): said {shown}, {left:.0f} s remained: {verdict}")
judge("a quarter in", min(said, key=lambda s: abs(s[0] - total / 4)))
decided = [s for s in said if re.search(r'\((\d+) of', s[2]) and int(re.search(r'\((\d+) of', s[2]).group(1)) > 0]
if decided:
    judge("first line after points were decided", decided[0])
PY
}
clock chaos-map "$bin" chaos-map --backend cpu --out "$out/c.csv"
clock basin "$bin" basin --backend cpu --out "$out/b.csv"
clock sweep "$bin" sweep --backend cpu --out "$out/s.csv"
clock sensitivity "$bin" sensitivity --backend cpu --out "$out/e.csv"
