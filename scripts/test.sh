#!/usr/bin/env bash
# The whole test suite, on a fresh Debian 12 machine: installs the packages, builds the debug and
# the sanitizer (ASan + UBSan) configurations, and runs every test in both.
# Then each decoder's libFuzzer target runs for 3 s (GEOREF_FUZZ_SECONDS; GEOREF_SKIP_FUZZ=1 skips).
# Usage: scripts/test.sh [preset ...]   (default: debug sanitize, then the fuzzers)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
presets=("$@")
[ ${#presets[@]} -gt 0 ] || presets=(debug sanitize)
jobs=$(nproc)
for preset in "${presets[@]}"; do
  echo "== ${preset}: configure, build, test"
  # Under ASan the daemon is slower: 12 power cuts instead of 100 (the debug pass runs 100), and
  # the sanitize test preset leaves out GeorefdBatching (two 24 s real-time flights; the other
  # daemon tests run with batched reads, the default, under ASan) and the 61 s real-rate fault
  # flight GeorefdFaults.UnplugGapGarbageBurstAndLostPps (the debug pass runs both; the reopen,
  # garbage and PPS-loss paths are under ASan in the hal, decoder and clock tests and the fuzzers).
  if [ "${preset}" = sanitize ]; then export GEOREF_POWER_CUTS=${GEOREF_POWER_CUTS:-12}; fi
  cmake --preset "${preset}" >/dev/null
  cmake --build --preset "${preset}" -j "${jobs}"
  # tests/ctest-cost-data.txt (the tests of 2 s and more, as ctest measured them) makes ctest
  # start the long ones first on a fresh build tree (the daemon's real-rate flights: 82 s of
  # power cuts, a 61 s fault flight, ...); ctest keeps its own measurements there after that.
  # One test per core: more (the real-rate tests mostly sleep) made the player's pacing test
  # miss its 10 ms p99 under the extra load.
  cost="build/${preset}/Testing/Temporary/CTestCostData.txt"
  [ -f "${cost}" ] || { mkdir -p "$(dirname "${cost}")" && cp tests/ctest-cost-data.txt "${cost}"; }
  ctest --preset "${preset}" -j "${jobs}"
done
# The arm64 hardware-in-the-loop test under qemu (docs/hil.md); exit 77 = skipped (loudly).
if [ "${GEOREF_SKIP_HIL:-0}" != 1 ] && [ $# -eq 0 ]; then
  rc=0
  GEOREF_HIL_HOST_BUILD=build/debug scripts/hil.sh || rc=$?
  [ "$rc" = 0 ] || [ "$rc" = 77 ] || exit "$rc"
fi
# The decoders' fuzz targets, briefly (scripts/fuzz.sh SECONDS for longer campaigns).
if [ "${GEOREF_SKIP_FUZZ:-0}" != 1 ] && [ $# -eq 0 ]; then
  scripts/fuzz.sh "${GEOREF_FUZZ_SECONDS:-3}"
fi
echo "== all tests passed (${presets[*]})"
