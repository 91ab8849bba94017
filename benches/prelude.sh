# Sourced by the timing scripts: strict mode, the binary ($1, default
# target/release/fullcar) as $bin, a scratch folder $out removed on exit,
# and the machine said first, since every figure is the machine's.
set -euo pipefail
bin="${1:-target/release/fullcar}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
echo "machine: $(nproc) cores, $cpu; binary: $bin"
