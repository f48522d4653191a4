#!/usr/bin/env bash
# The arm64 hardware-in-the-loop test (docs/hil.md): the cross-built georefd in a qemu virt guest
# (Debian's arm64 kernel), the receiver stream into a 16550 UART, camera pulses on the PL061 GPIO
# line 3 through QMP, the PPS over a second UART. Called by scripts/hil.sh.
# Usage: tests/hil/run.sh GEOREFD_ARM64 HOST_TOOLS_DIR [WORK_DIR]
# GEOREF_HIL_READ_BATCH_MS sets the guest's [receiver] read_batch_ms (default: georefd's, 100).
# Exit: 0 passed, 1 failed, 77 skipped (qemu, the cross compiler or the arm64 packages missing).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
georefd="${1:?usage: run.sh GEOREFD_ARM64 HOST_TOOLS_DIR [WORK_DIR]}"
tools="${2:?usage: run.sh GEOREFD_ARM64 HOST_TOOLS_DIR [WORK_DIR]}"
work="${3:-$repo/build/hil-run}"
cache="${GEOREF_HIL_CACHE:-/var/cache/georef-hil}"
sysroot="${GEOREF_ARM64_SYSROOT:-$cache/sysroot}"
crosslib=/usr/aarch64-linux-gnu/lib

skip() {
  echo "=================================================================" >&2
  echo "HIL SKIPPED: $*" >&2
  echo "  (scripts/install-hil-deps.sh installs what is missing; docs/hil.md)" >&2
  echo "=================================================================" >&2
  exit 77
}
command -v qemu-system-aarch64 >/dev/null || skip "qemu-system-aarch64 not found (package qemu-system-arm)"
command -v aarch64-linux-gnu-gcc >/dev/null || skip "aarch64-linux-gnu-gcc not found (package gcc-aarch64-linux-gnu)"
command -v cpio >/dev/null || skip "cpio not found"
kernel=$(ls "$sysroot"/boot/vmlinuz-*-arm64 2>/dev/null | sort -V | tail -n 1 || true)
[ -n "$kernel" ] || skip "no arm64 kernel in $sysroot/boot (linux-image-6.1.0-*-arm64)"
[ -x "$sysroot/bin/busybox" ] || skip "no arm64 busybox-static in $sysroot/bin"
[ -x "$georefd" ] || { echo "HIL: FAILED: no georefd at $georefd" >&2; exit 1; }
file -L "$georefd" | grep -q 'ARM aarch64' || { echo "HIL: FAILED: $georefd is not an aarch64 binary" >&2; exit 1; }
for t in georef-simstream georef-play; do
  [ -x "$tools/$t" ] || { echo "HIL: FAILED: no $tools/$t" >&2; exit 1; }
done

rm -rf "$work"
mkdir -p "$work"
echo "== HIL: work directory $work"

# 1. The simulated flight: NovAtel binary at 200 Hz, PPS, no event marks. Pulses every 10 ms give
#    a dense truth table (50 Hz nav: what the emulated 16550 sustains under TCG, see docs/hil.md)
#    to give (truth.csv) to interpolate at the guest's event times; the recording's
#    camera edges are not played into the guest (the camera pulses come from QMP).
"$tools/georef-simstream" --out "$work/sim" --protocol novatel --duration-s "${GEOREF_HIL_FLIGHT_S:-49}" \
  --nav-rate-hz "${GEOREF_HIL_NAV_RATE_HZ:-50}" --pulse-interval-s 0.01 --no-marks >"$work/simstream.log" 2>&1 ||
  { cat "$work/simstream.log"; echo "HIL: FAILED: georef-simstream" >&2; exit 1; }

# 2. The initramfs.
root="$work/rootfs"
mkdir -p "$root"/{bin,usr/bin,lib/aarch64-linux-gnu,etc/georef,proc,sys,dev,run,tmp,var/lib/georef}
cp "$sysroot/bin/busybox" "$root/bin/busybox"
ln -s busybox "$root/bin/sh"
install -m 755 "$georefd" "$root/usr/bin/georefd"
aarch64-linux-gnu-strip "$root/usr/bin/georefd"
aarch64-linux-gnu-gcc -O2 -Wall -Wextra -static -o "$root/bin/pps-relay" "$here/pps_relay.c"
install -m 755 "$here/init.sh" "$root/init"
# The dynamic loader and every shared library georefd needs, found by its DT_NEEDED closure.
cp -L "$crosslib/ld-linux-aarch64.so.1" "$root/lib/ld-linux-aarch64.so.1"
libdirs=("$sysroot/usr/lib/aarch64-linux-gnu" "$sysroot/lib/aarch64-linux-gnu" "$crosslib")
declare -A seen=()
queue=("$root/usr/bin/georefd")
while [ ${#queue[@]} -gt 0 ]; do
  f="${queue[0]}"; queue=("${queue[@]:1}")
  for lib in $(readelf -d "$f" | sed -n 's/.*Shared library: \[\(.*\)\]/\1/p'); do
    [ -n "${seen[$lib]:-}" ] && continue
    seen[$lib]=1
    [ "$lib" = ld-linux-aarch64.so.1 ] && continue
    found=""
    for d in "${libdirs[@]}"; do
      if [ -e "$d/$lib" ]; then found="$d/$lib"; break; fi
    done
    [ -n "$found" ] || { echo "HIL: FAILED: $lib (needed by $(basename "$f")) not in the sysroot" >&2; exit 1; }
    cp -L "$found" "$root/lib/aarch64-linux-gnu/$lib"
    aarch64-linux-gnu-strip --strip-unneeded "$root/lib/aarch64-linux-gnu/$lib" 2>/dev/null || true
    queue+=("$root/lib/aarch64-linux-gnu/$lib")
  done
done
echo "== HIL: georefd needs ${#seen[@]} shared libraries: ${!seen[*]}"

origin=$(/usr/bin/python3 -c 'import json,sys; p=json.load(open(sys.argv[1])); print(p["origin_lat_deg"], p["origin_lon_deg"])' "$work/sim/plan.json")
cat >"$root/etc/georef/georefd.toml" <<TOML
# georefd in the HIL guest (tests/hil/run.sh).
[receiver]
path = "/dev/ttyS0"
kind = "serial"
protocol = "novatel"
baud = 460800
${GEOREF_HIL_READ_BATCH_MS:+read_batch_ms = ${GEOREF_HIL_READ_BATCH_MS}}

[camera]
source = "gpio"
chip = "gpiochip0"
line = 3
edge = "rising"
delay_ms = 2.0
exposure_ms = 3.0

[pps]
source = "edge-fifo"
fifo = "/run/georef/pps.fifo"
fifo_line = 1

[frame]
origin_lat_deg = ${origin% *}
origin_lon_deg = ${origin#* }
grid = "utm"

[navigation]
max_gap_ms = 50
max_extrapolation_ms = 10
# Events wait up to 20 s for navigation: the UART stall of the test then queues more than 64.
max_wait_ms = 20000

[output]
eo_log = "/var/lib/georef/eo.csv"
format = "csv"
status_interval_s = 5

[recorder]
directory = "/var/lib/georef"
prefix = "flight"
flush_interval_ms = 500

[realtime]
lock_memory = true
sched_fifo_priority = 10
TOML
(cd "$root" && find . | sort | cpio -o -H newc --quiet | gzip -1) >"$work/initrd.gz"
echo "== HIL: initramfs $(du -k "$work/initrd.gz" | cut -f1) KiB, kernel $(basename "$kernel")"

# 3. Boot, fly, check.
exec /usr/bin/python3 "$here/drive.py" --work "$work" --kernel "$kernel" --initrd "$work/initrd.gz" \
  --player "$tools/georef-play"
