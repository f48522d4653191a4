#!/usr/bin/env bash
# Runs every decoder's libFuzzer target for SECONDS each (default 20), seeded from the shared
# fixtures, with ASan + UBSan; the corpora grow in build/fuzz/corpus/<target>. Any crash, leak,
# sanitizer report or broken counter invariant fails the run and leaves the input in build/fuzz/.
# For a long campaign: scripts/fuzz.sh 3600   (docs/fuzzing.md)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-20}"
scripts/install-deps.sh
cmake --preset fuzz >/dev/null
# Only the fuzz targets (and what they link: core): the rest of the tree is not fuzzed.
cmake --build --preset fuzz -j "$(nproc)" --target fuzz_applanix fuzz_novatel fuzz_ubx fuzz_nmea fuzz_auto
fixtures="${GEOREF_FIXTURES:-$(pwd)/../shared/fixtures}"
declare -A seeds=([applanix]=applanix [novatel]=novatel [ubx]=ublox [nmea]=nmea [auto]=".")
for target in applanix novatel ubx nmea auto; do
  corpus="build/fuzz/corpus/${target}"
  mkdir -p "${corpus}"
  if [ -d "${fixtures}/${seeds[$target]}" ]; then
    find "${fixtures}/${seeds[$target]}" -type f ! -name '*.md' ! -name '*.chk' ! -name 'SHA256SUMS' \
      -exec cp -n {} "${corpus}/" \;
  else
    echo "fuzz: fixtures not found at ${fixtures}: ${target} starts from an empty corpus"
  fi
  echo "== fuzz_${target}: ${seconds} s"
  (cd build/fuzz && "./tests/fuzz/fuzz_${target}" -max_total_time="${seconds}" -max_len=65536 \
      -print_final_stats=1 "corpus/${target}" 2>&1 | tail -n 12)
done
echo "== fuzzing finished without findings"
