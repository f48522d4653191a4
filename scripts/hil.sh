#!/usr/bin/env bash
# The arm64 hardware-in-the-loop test (docs/hil.md): cross-builds georefd (preset arm64), builds
# the host tools it needs (build/h5: georef-simstream, georef-play), boots Debian's arm64 kernel
# under qemu and flies a simulated flight through the guest's UART and GPIO drivers.
# Exit: 0 passed, 1 failed, 77 SKIPPED (qemu / cross compiler / arm64 packages not available).
# GEOREF_HIL_INSTALL=1 runs scripts/install-hil-deps.sh first (needs root and the Debian mirror).
set -euo pipefail
cd "$(dirname "$0")/.."
skip() { echo "=== HIL SKIPPED: $* (scripts/install-hil-deps.sh; docs/hil.md)" >&2; exit 77; }
if [ "${GEOREF_HIL_INSTALL:-0}" = 1 ]; then
  scripts/install-hil-deps.sh || skip "scripts/install-hil-deps.sh failed"
fi
command -v qemu-system-aarch64 >/dev/null || skip "qemu-system-aarch64 not installed"
command -v aarch64-linux-gnu-g++ >/dev/null || skip "aarch64-linux-gnu-g++ not installed"
hil_cache=${GEOREF_HIL_CACHE:-/var/cache/georef-hil}
[ -d "$hil_cache/sysroot/usr/lib/aarch64-linux-gnu" ] || skip "no arm64 sysroot in $hil_cache"
jobs=$(nproc)
echo "== HIL: cross build (preset arm64)"
[ -f build/arm64/build.ninja ] || cmake --preset arm64 >/dev/null
cmake --build --preset arm64 -j "$jobs"
# The host tools: from an existing build (GEOREF_HIL_HOST_BUILD, e.g. build/debug from
# scripts/test.sh), else a release build of just these two in build/h5.
host_build=${GEOREF_HIL_HOST_BUILD:-build/h5}
echo "== HIL: host tools (${host_build})"
[ -f "${host_build}/build.ninja" ] || cmake -S . -B "${host_build}" -G Ninja \
  -DCMAKE_BUILD_TYPE=Release -DGEOREF_BUILD_TESTS=OFF -DGEOREF_BUILD_BENCHMARKS=OFF >/dev/null
ninja -C "${host_build}" -j "$jobs" georef-simstream georef-play
exec tests/hil/run.sh build/arm64/firmware/georefd "${host_build}/tools/player" build/hil-run
