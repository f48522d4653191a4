#!/usr/bin/env bash
# Whole host commands as a user runs them, on the simulator's block10000 (docs/performance.md,
# "Whole commands at 10,000 images"): wall, user and system CPU and max RSS of each process.
# usage: scripts/bench-commands.sh [GEOREF] [WORKDIR]   (defaults: the release build, /tmp/georef-bench)
set -euo pipefail
cd "$(dirname "$0")/.."
georef="${1:-build/release/tools/georef}"
work="${2:-/tmp/georef-bench}"
[ -x "$georef" ] || { echo "bench-commands: $georef not found (build the release preset)"; exit 1; }
command -v /usr/bin/time >/dev/null || { echo "bench-commands: /usr/bin/time missing (apt-get install time)"; exit 1; }
project="$work/block10000"
[ -d "$project" ] || "$georef" simulate --preset block10000 --out "$project" > /dev/null
runs="$work/runs"
rm -rf "$runs"
mkdir -p "$runs"
run() {
  local name=$1
  shift
  if /usr/bin/time -f "%e %U %S %M" -o "$runs/$name.time" "$@" > "$runs/$name.log" 2>&1; then
    read -r wall user sys rss < "$runs/$name.time"
    awk -v n="$name" -v w="$wall" -v u="$user" -v s="$sys" -v r="$rss" \
      'BEGIN { printf "%-28s wall %6.2f s  CPU %6.2f s  max RSS %5.0f MB\n", n, w, u + s, r / 1024 }'
  else
    echo "$name: failed (see $runs/$name.log)"
  fi
}
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
run at "$georef" at "$project" --out "$runs/at" -q
for method in two-step one-step one-step-corr two-step-corr; do
  run "calibrate $method" "$georef" calibrate "$project" --method "$method" --out "$runs/$method" -q
done
run evaluate "$georef" evaluate "$project" --calibration "$runs/two-step/calibration.json" \
  --out "$runs/evaluate"
run "export metashape" "$georef" export metashape --eo "$runs/at/eo.csv" --project "$project" \
  --crs EPSG:32632 --out "$runs/metashape.txt" -q
run "export colmap" "$georef" export colmap --eo "$runs/at/eo.csv" --project "$project" \
  --crs EPSG:32632 --out "$runs/colmap" -q
