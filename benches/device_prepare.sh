#!/usr/bin/env bash
# Readies .device/ for benches/gpu_session.sh on a GPU machine that has no
# Rust toolchain and maybe no Vulkan loader: a release build of fullcar and
# the Debian package of the loader (libvulkan1, unpacked there only if the
# machine lacks one). Run on the build machine (x86-64 Linux, apt); .device/
# is ignored by git and travels with the device tool's `carry`.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
mkdir -p .device/debs
cp target/release/fullcar .device/fullcar
lists=$(mktemp -d)
mkdir -p "$lists/partial"
o=(-oAPT::Architecture=amd64 -oAPT::Architectures=amd64 "-oDir::State::Lists=$lists")
apt-get "${o[@]}" update -qq
(cd .device/debs && rm -f ./*.deb && apt-get "${o[@]}" download -qq libvulkan1)
rm -rf "$lists"
du -sh .device
