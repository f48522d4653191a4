#!/usr/bin/env bash
# georefd's EO latency with tagging in flight on (docs/performance.md, "georefd with [images]"):
# the same simulated flight (200 Hz NovAtel INSPVAX, one exposure per second, PPS) played at real
# rate three times, interleaved ROUNDS times: without [images], with sidecars, and with embedding,
# the images written by georef-fake-camera at each pulse as camera-sized JPEGs (--pixels, default
# 6000x4000, about 12 MB each). Prints each run's EO latency p50/p99 and CPU from georefd's own
# status line (latency: from the read of the bytes that completed the bracket to the EO record
# written), and the images' counts.
# Usage: tests/bench/bench_georefd_images.sh [BUILD_DIR] [SECONDS] [ROUNDS]
#        (default build/release, 60, 2; GEOREFD_BENCH_PIXELS=WxH for another frame size)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
seconds=${2:-60}
rounds=${3:-2}
pixels=${GEOREFD_BENCH_PIXELS:-6000x4000}
camera=$build/tests/daemon/georef-fake-camera
if [ ! -x "$build/firmware/georefd" ] || [ ! -x "$camera" ]; then
  cmake --preset release >/dev/null
  cmake --build "$build" --target georefd georef-play georef-simstream georef-fake-camera
fi
work=$(mktemp -d /tmp/georefd-images-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT
"$build/tools/player/georef-simstream" --duration-s "$seconds" --pulse-interval-s 1 \
  --out "$work/flight" > /dev/null

config() {  # $1: name, $2: "" | sidecar | embed
  mkdir -p "$work/$1/rec" "$work/$1/images"
  cat > "$work/$1/georefd.toml" <<TOML
[receiver]
path = "$work/nav.pty"
kind = "fd"
protocol = "novatel"
[camera]
source = "edge-fifo"
fifo = "$work/camera.fifo"
delay_ms = 2
exposure_ms = 3
[pps]
source = "edge-fifo"
fifo = "$work/pps.fifo"
fifo_line = 1
[frame]
origin_lat_deg = 45.2
origin_lon_deg = 9.15
[output]
eo_log = "$work/$1/eo.csv"
status_interval_s = 0
[recorder]
directory = "$work/$1/rec"
TOML
  if [ -n "$2" ]; then
    printf '[images]\ndirectory = "%s"\nembed = %s\n' "$work/$1/images" \
      "$([ "$2" = embed ] && echo true || echo false)" >> "$work/$1/georefd.toml"
  fi
}

run() {  # $1: name, $2: "" | sidecar | embed
  config "$1" "$2"
  rm -f "$work/camera.fifo" "$work/trigger.fifo" "$work/pps.fifo"
  mkfifo "$work/camera.fifo" "$work/trigger.fifo" "$work/pps.fifo"
  "$build/firmware/georefd" --config "$work/$1/georefd.toml" -q > "$work/$1/daemon.log" 2>&1 &
  local daemon=$!
  "$camera" --trigger "$work/trigger.fifo" --forward "$work/camera.fifo" --dir "$work/$1/images" \
    --pixels "$pixels" --clock-offset-s 7203.25 --write-delay-ms 500 > "$work/$1/camera.log" 2>&1 &
  local cam=$!
  "$build/tools/player/georef-play" "$work/flight/flight.grec" --pty "$work/nav.pty" \
    --line-fifo 0="$work/trigger.fifo" --line-fifo 1="$work/pps.fifo" --start-delay-ms 3000 \
    > "$work/$1/play.log" 2>&1
  wait "$cam" || true
  sleep 0.5
  kill -TERM "$daemon"
  wait "$daemon" || true
  local status
  status=$(grep "georefd: up" "$work/$1/daemon.log" | tail -1)
  printf '  %-8s %s; %s' "${2:-off}" \
    "$(echo "$status" | grep -o "latency p50 [0-9]* us p99 [0-9]* us ([0-9]*)")" \
    "$(echo "$status" | grep -o "cpu [0-9.]* s ([0-9.]* % of a core")"
  if [ -n "$2" ]; then
    printf '; %s; %s MB of images' "$(echo "$status" | grep -o "images [0-9]* files, [0-9]* tagged")" \
      "$(du -sm "$work/$1/images" | cut -f1)"
  fi
  echo
  rm -rf "$work/$1"
}

echo "== georefd EO latency with tagging in flight, release, ${seconds} s at real rate, ${pixels} JPEGs"
for r in $(seq 1 "$rounds"); do
  echo "round $r"
  run "off-$r" ""
  run "side-$r" sidecar
  run "embed-$r" embed
done
