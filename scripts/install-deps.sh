#!/usr/bin/env bash
# Installs the Debian 12 packages georef needs to build and test. Idempotent: packages that are
# already installed are left alone, so a second run costs one dpkg query.
# Run as root, or as a user who may sudo.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libgeographiclib-dev geographiclib-tools
  libgtest-dev libgmock-dev libbenchmark-dev nlohmann-json3-dev
  libcli11-dev libserialport-dev libgpiod-dev pps-tools socat
  libtomlplusplus-dev libsystemd-dev libsuitesparse-dev libceres-dev valgrind chromium
  libproj-dev proj-data proj-bin libcsv-dev libexiv2-dev libpugixml-dev libimage-exiftool-perl libjpeg-turbo-progs ccache
  stress-ng python3 time
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  as_root=()
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "install-deps: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
    as_root=(sudo)
  fi
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  "${as_root[@]}" apt-get update -qq
  "${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
# The arm64 HIL test's toolchain, emulator and arm64 packages (scripts/hil.sh skips without them).
if [ "${GEOREF_SKIP_HIL:-0}" != 1 ]; then
  "$(dirname "$0")/install-hil-deps.sh" ||
    echo "install-deps: HIL dependencies unavailable (scripts/hil.sh will skip)" >&2
fi
