#!/usr/bin/env bash
# georefd's cost and latency on a simulated flight played at real rate through a pty
# (docs/performance.md): 200 Hz NovAtel INSPVAX + 1 exposure per second, host edges with PPS.
#  1. CPU share of one core and EO latency (p50/p99) of the release build over SECONDS of flight,
#     from georefd's own status line (CLOCK_PROCESS_CPUTIME_ID; latency from the read of the
#     bytes that completed the bracket to the EO record written and sent).
#  2. Instructions per second of flight under callgrind (valgrind): two runs of different length,
#     the difference divided by the difference in flight time (start-up cancels out).
# Usage: tests/bench/bench_georefd.sh [BUILD_DIR] [SECONDS]   (default build/release, 60)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
seconds=${2:-60}
if [ ! -x "$build/firmware/georefd" ] || [ ! -x "$build/tools/player/georef-play" ]; then
  cmake --preset release >/dev/null
  cmake --build "$build" --target georefd georef-play georef-simstream
fi
work=$(mktemp -d /tmp/georefd-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/rec"

config() {  # $1: name
  cat > "$work/$1.toml" <<TOML
[receiver]
path = "$work/nav.pty"
kind = "fd"
protocol = "novatel"
[camera]
source = "edge-fifo"
fifo = "$work/edges.fifo"
delay_ms = 2
exposure_ms = 3
[pps]
source = "edge-fifo"
fifo = "$work/edges.fifo"
fifo_line = 1
[frame]
origin_lat_deg = 45.2
origin_lon_deg = 9.15
[output]
eo_log = "$work/$1.csv"
status_interval_s = 0
[recorder]
directory = "$work/rec"
TOML
}

play_with() {  # $1: flight dir, $2...: the daemon command line
  local flight=$1
  shift
  "$@" > "$work/daemon.log" 2>&1 &
  local daemon=$!
  "$build/tools/player/georef-play" "$flight/flight.grec" --pty "$work/nav.pty" \
    --edges "$work/edges.fifo" --start-delay-ms 1500 > "$work/play.log" 2>&1
  sleep 0.5
  kill -TERM "$daemon"
  wait "$daemon" || true
}

flight() {  # $1: seconds -> $work/flight-$1
  [ -d "$work/flight-$1" ] || "$build/tools/player/georef-simstream" --duration-s "$1" \
    --pulse-interval-s 1 --out "$work/flight-$1" > /dev/null
}

echo "== georefd, release, ${seconds} s of flight at real rate (200 Hz nav, 1 event/s, PPS)"
flight "$seconds"
config live
play_with "$work/flight-$seconds" "$build/firmware/georefd" --config "$work/live.toml" -q
status=$(grep "georefd: up" "$work/daemon.log" | tail -1)
echo "$status" | grep -o "EO [0-9]* ([0-9]* no pose, [0-9]* flagged)"
echo "$status" | grep -o "cpu [0-9.]* s ([0-9.]* % of a core; process user [0-9.]* s, system [0-9.]* s)"
echo "$status" | grep -o "latency p50 [0-9]* us p99 [0-9]* us ([0-9]*)"
grep -o "timing bytes: .*" "$work/play.log" || true

if command -v valgrind > /dev/null; then
  echo "== instructions per second of flight (callgrind; difference of a 10 s and a 30 s flight)"
  declare -A ir
  for s in 10 30; do
    flight "$s"
    config "cg$s"
    play_with "$work/flight-$s" valgrind --tool=callgrind --callgrind-out-file="$work/cg$s.out" \
      "$build/firmware/georefd" --config "$work/cg$s.toml" -q
    ir[$s]=$(grep -E "^(summary|totals):" "$work/cg$s.out" | head -1 | awk '{print $2}')
    echo "  ${s} s of flight: ${ir[$s]} instructions in total (start-up included)"
  done
  per_s=$(( (ir[30] - ir[10]) / 20 ))
  echo "  per second of flight: ${per_s} instructions"
else
  echo "valgrind not installed: instruction counts skipped"
fi
