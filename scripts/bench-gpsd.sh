#!/usr/bin/env bash
# The gpsd comparison, kept under its old name: scripts/bench-decode.py (gpsdecode -j against
# georef decode -f jsonl on every NMEA and UBX capture, MB/s of the CSV on NovAtel and Applanix;
# inputs of 100 MB, interleaved runs, wall and CPU time) on the release preset's georef, as this
# script always measured. Options are passed on (--georef PATH, --baseline PATH, --runs N, ...).
set -euo pipefail
cd "$(dirname "$0")/.."
georef=build/release/tools/georef
for arg in "$@"; do case "$arg" in --georef | --georef=*) georef= ;; esac; done
if [ -n "$georef" ]; then
  [ -x "$georef" ] || { echo "bench-gpsd: build the release preset first (or --georef PATH)"; exit 1; }
  set -- --georef "$georef" "$@"
fi
exec python3 scripts/bench-decode.py "$@"
