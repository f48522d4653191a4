#!/usr/bin/env bash
# The main job, on a fresh Debian 12 machine: installs the packages, builds the release
# configuration, and flies a simulated flight through the real on-board daemon:
#   georef-simstream (a 30 s NovAtel stream at 200 Hz, camera pulses, PPS, with the truth)
#   -> georef-play (into a pseudo-terminal and an edge FIFO, at the original timing)
#   -> georefd (decoders, clock model, interpolation, boresight/lever arm; EO log + recording)
# then shows the EO log, its error against the truth, and that `georef replay` of georefd's
# recording gives the same EO log byte for byte. Everything goes into out/sample/.
# Also replays the bundled sample flight (data/sample) through the core: out/sample/core/eo.csv.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target georefd georef georef-simstream georef-play \
  georef-compare-truth georef-replay-sample
bin=build/release
out=out/sample
rm -rf "$out"
mkdir -p "$out/rec"
out_abs=$(cd "$out" && pwd)

echo "== 1. a simulated flight: 30 s, NovAtel INSPVAX at 200 Hz, a pulse every 2 s, PPS"
"$bin/tools/player/georef-simstream" --duration-s 30 --out "$out/sim"
origin_lat=45.2
origin_lon=9.15

cat > "$out/georefd.toml" <<TOML
# georefd for the sample: the receiver on a pty, camera and PPS edges on an edge FIFO (the
# replay twin of GPIO lines; docs/georefd.md).
[receiver]
path = "$out_abs/nav.pty"
kind = "fd"
protocol = "auto"
[camera]
source = "edge-fifo"
fifo = "$out_abs/edges.fifo"
fifo_line = 0
delay_ms = 2
exposure_ms = 3
[pps]
source = "edge-fifo"
fifo = "$out_abs/edges.fifo"
fifo_line = 1
[frame]
origin_lat_deg = $origin_lat
origin_lon_deg = $origin_lon
grid = "utm"
[output]
eo_log = "$out_abs/eo.csv"
status_interval_s = 10
[recorder]
directory = "$out_abs/rec"
TOML

echo "== 2. georefd, fed at real time by georef-play (30 s)"
"$bin/firmware/georefd" --config "$out/georefd.toml" 2> "$out/georefd.log" &
daemon=$!
"$bin/tools/player/georef-play" "$out/sim/flight.grec" --pty "$out_abs/nav.pty" \
  --edges "$out_abs/edges.fifo" --start-delay-ms 500 --report "$out/play.json" > "$out/play.log" 2>&1
sleep 0.5
kill -TERM "$daemon"
wait "$daemon"
grep "georefd: up" "$out/georefd.log" | tail -1 | fold -s -w 110

echo "== 3. the EO log ($out/eo.csv), first columns"
cut -d, -f1-3,24-26,30-32,44 "$out/eo.csv" | head -8
echo "   ..."

echo "== 4. against the truth (the first exposures come before the clock model locks: clock-coarse)"
"$bin/tools/georef-compare-truth" "$out/eo.csv" "$out/sim/truth.csv"

echo "== 5. georef replay of georefd's recording"
"$bin/tools/georef" replay "$out"/rec/*.grec -o "$out/replayed.csv"
# Not `cmp ... && echo`: set -e ignores a failure on the left of &&, and the script would go on
# and exit 0 with a replay that differs from the live run.
if ! cmp "$out/eo.csv" "$out/replayed.csv"; then
  echo "   the replay's EO log differs from the live one" >&2
  exit 1
fi
echo "   the replay's EO log is byte-identical to the live one"

echo "== 6. the bundled sample flight (data/sample) through the on-board core"
# Exit 1 (and so the script) if an exposure has no pose or is beyond the bounds that the test
# sample.replay_bundled_flight holds it to.
"$bin/tools/georef-replay-sample" data/sample --out "$out/core" --max-mm 0.1 --max-mgon 0.04
