#!/usr/bin/env bash
# georefd's cost and latency on a simulated flight played at real rate through a pty
# (docs/performance.md): 200 Hz NovAtel INSPVAX + 1 exposure per second, host edges with PPS
# (camera and PPS each on a FIFO of its own, as they are on GPIO lines).
#  1. CPU share of one core and EO latency (p50/p99) of the release build over SECONDS of flight,
#     from georefd's own status line (CLOCK_PROCESS_CPUTIME_ID; latency from the read of the
#     bytes that completed the bracket to the EO record written and sent).
#  2. System calls and wake-ups per second of flight under `strace -c -f` (if installed): a
#     20 s flight, the counts divided by the time the daemon ran.
#     Then bench_wakeup_floor (if built): the CPU of a loop that only wakes up 5, 10, 20 times a
#     second, the platform's floor for a daemon with as many wake-ups.
#  3. Instructions per second of flight under callgrind (valgrind): two runs of different length,
#     the difference divided by the difference in flight time (start-up cancels out).
# Usage: tests/bench/bench_georefd.sh [BUILD_DIR] [SECONDS]   (default build/release, 60)
# Environment: GEOREFD=path runs another georefd binary (e.g. a copy of an older build) with
# BUILD_DIR's player; GEOREFD_BENCH_TOML="key = value" lines are appended to [receiver] (e.g.
# "read_batch_ms = 0" for the prompt reads), GEOREFD_BENCH_RECORDER_TOML to [recorder] (e.g.
# "fsync = false"); GEOREFD_BENCH_STRACE=0 skips step 2,
# GEOREFD_BENCH_CALLGRIND=0 step 3.
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
seconds=${2:-60}
if [ ! -x "$build/firmware/georefd" ] || [ ! -x "$build/tools/player/georef-play" ]; then
  cmake --preset release >/dev/null
  cmake --build "$build" --target georefd georef-play georef-simstream
fi
georefd=${GEOREFD:-$build/firmware/georefd}
work=$(mktemp -d /tmp/georefd-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/rec"

config() {  # $1: name
  cat > "$work/$1.toml" <<TOML
[receiver]
path = "$work/nav.pty"
kind = "fd"
protocol = "novatel"
${GEOREFD_BENCH_TOML:-}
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
eo_log = "$work/$1.csv"
status_interval_s = 0
[recorder]
directory = "$work/rec"
${GEOREFD_BENCH_RECORDER_TOML:-}
TOML
}

play_with() {  # $1: flight dir, $2...: the daemon command line
  local flight=$1
  shift
  "$@" > "$work/daemon.log" 2>&1 &
  local daemon=$!
  "$build/tools/player/georef-play" "$flight/flight.grec" --pty "$work/nav.pty" \
    --line-fifo 0="$work/camera.fifo" --line-fifo 1="$work/pps.fifo" --start-delay-ms 1500 > "$work/play.log" 2>&1
  sleep 0.5
  # The daemon itself, also when it runs under strace (its child then).
  kill -TERM "$(pgrep -P "$daemon" || echo "$daemon")"
  wait "$daemon" || true
}

flight() {  # $1: seconds -> $work/flight-$1
  [ -d "$work/flight-$1" ] || "$build/tools/player/georef-simstream" --duration-s "$1" \
    --pulse-interval-s 1 --out "$work/flight-$1" > /dev/null
}

echo "== georefd, release, ${seconds} s of flight at real rate (200 Hz nav, 1 event/s, PPS)"
flight "$seconds"
config live
play_with "$work/flight-$seconds" "$georefd" --config "$work/live.toml" -q
status=$(grep "georefd: up" "$work/daemon.log" | tail -1)
echo "$status" | grep -o "EO [0-9]* ([0-9]* no pose, [0-9]* flagged)"
echo "$status" | grep -o "cpu [0-9.]* s ([0-9.]* % of a core; process user [0-9.]* s, system [0-9.]* s)"
echo "$status" | grep -o "latency p50 [0-9]* us p99 [0-9]* us ([0-9]*)"
grep -o "timing bytes: .*" "$work/play.log" || true
echo "$status" | grep -o "serial: .*" || true
# The platform's floor: what the same number of wake-ups costs a loop that does nothing else.
if [ -x "$build/tests/bench_wakeup_floor" ]; then
  wakeups=$(echo "$status" | grep -o "serial: [0-9]* reads" | grep -o "[0-9]*" || echo 0)
  echo "== the platform's cost of waking up (bench_wakeup_floor; georefd made $((wakeups / seconds)) port reads/s)"
  "$build/tests/bench_wakeup_floor" 5 10 20 --seconds 10
fi

if [ "${GEOREFD_BENCH_STRACE:-1}" = 0 ]; then
  echo "strace and the wake-up floor skipped (GEOREFD_BENCH_STRACE=0)"
elif command -v strace > /dev/null; then
  echo "== system calls per second the daemon ran (strace -c -f, 20 s flight)"
  flight 20
  config st
  t0=$(date +%s.%N)
  play_with "$work/flight-20" strace -c -f -o "$work/strace.txt" "$georefd" --config "$work/st.toml" -q
  t1=$(date +%s.%N)
  # strace's table: % time, seconds, usecs/call, calls, [errors,] syscall.
  awk -v dt="$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')" '
    /^-+/ { body = 1; next }
    body && NF >= 5 && ($4 / dt >= 0.5 || $NF == "total") {
      errors = NF == 6 ? $5 : 0
      printf "  %-12s %6d calls (%d failed), %6.1f per s, %5d us each (strace)\n", $NF, $4, errors, $4 / dt, $3 }
  ' "$work/strace.txt"
else
  echo "strace not installed: system call counts skipped"
fi

if [ "${GEOREFD_BENCH_CALLGRIND:-1}" = 0 ]; then
  echo "callgrind skipped (GEOREFD_BENCH_CALLGRIND=0)"
elif command -v valgrind > /dev/null; then
  echo "== instructions per second of flight (callgrind; difference of a 10 s and a 30 s flight)"
  declare -A ir
  for s in 10 30; do
    flight "$s"
    config "cg$s"
    play_with "$work/flight-$s" valgrind --tool=callgrind --callgrind-out-file="$work/cg$s.out" \
      "$georefd" --config "$work/cg$s.toml" -q
    ir[$s]=$(grep -E "^(summary|totals):" "$work/cg$s.out" | head -1 | awk '{print $2}')
    echo "  ${s} s of flight: ${ir[$s]} instructions in total (start-up included)"
  done
  per_s=$(( (ir[30] - ir[10]) / 20 ))
  echo "  per second of flight: ${per_s} instructions"
else
  echo "valgrind not installed: instruction counts skipped"
fi
