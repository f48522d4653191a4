#!/usr/bin/env bash
# Installs what the arm64 hardware-in-the-loop test (docs/hil.md, scripts/hil.sh) needs.
# Idempotent: a second run costs a few dpkg queries and file tests.
#
# Host packages (amd64, installed): qemu-system-arm, the aarch64 cross compiler, cpio, file.
# Target packages (arm64): NOT installed into the system. They are fetched with
# `apt-get download` into /var/cache/georef-hil (GEOREF_HIL_CACHE)/debs and unpacked with `dpkg -x` into the sysroot
# /var/cache/georef-hil (GEOREF_HIL_CACHE)/sysroot. Reason: some -dev packages (libgeographiclib-dev) are not
# Multi-Arch: same, so installing the :arm64 one would remove the amd64 one the host build
# needs. The sysroot holds the arm64 libraries, headers and .pc files, busybox-static and the
# Debian arm64 kernel (boot/vmlinuz-*).
#
# Needs `dpkg --add-architecture arm64` once (so that apt knows the arm64 package lists); that
# and `apt-get update` are done only when the arm64 lists are missing.
# Usage: scripts/install-hil-deps.sh            (exit 0: ready; non-zero: something missing)
set -euo pipefail
cd "$(dirname "$0")/.."
cache="${GEOREF_HIL_CACHE:-/var/cache/georef-hil}"
debs="$cache/debs"
sysroot="$cache/sysroot"

as_root=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-hil-deps: need root (or sudo)" >&2; exit 1; }
  as_root=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive

host_packages=(qemu-system-arm gcc-aarch64-linux-gnu g++-aarch64-linux-gnu cpio file python3
               pkg-config libeigen3-dev nlohmann-json3-dev libcli11-dev)
# arm64 packages unpacked into the sysroot: the libraries georefd links and their run-time
# dependencies (libsystemd0's), busybox for the guest's user space. The kernel is added below.
target_packages=(
  libgpiod-dev libgpiod2
  libserialport-dev libserialport0
  libgeographiclib-dev libgeographiclib23
  libtomlplusplus-dev libtomlplusplus3
  libsystemd-dev libsystemd0 libcap2 libgcrypt20 libgpg-error0 liblz4-1 liblzma5 libzstd1
  busybox-static
)

updated=0
apt_update() {
  if [ "$updated" = 0 ]; then
    "${as_root[@]}" apt-get update -qq
    updated=1
  fi
}

# Fast path: everything was unpacked before for this package list (GEOREF_HIL_REFRESH=1 looks for
# newer versions in the apt lists again).
want="${host_packages[*]} | ${target_packages[*]}"
if [ "${GEOREF_HIL_REFRESH:-0}" != 1 ] && [ -f "$cache/ready" ] && [ "$(cat "$cache/ready")" = "$want" ] &&
   dpkg --print-foreign-architectures | grep -qx arm64 &&
   dpkg-query -W -f='${Status}\n' "${host_packages[@]}" 2>/dev/null | grep -c 'install ok installed' |
     grep -qx "${#host_packages[@]}"; then
  echo "install-hil-deps: ready (cached in $cache; kernel $(cat "$cache/kernel-package"))"
  exit 0
fi

# 1. arm64 as a foreign architecture (package lists only; nothing arm64 is installed).
if ! dpkg --print-foreign-architectures | grep -qx arm64; then
  echo "install-hil-deps: dpkg --add-architecture arm64"
  "${as_root[@]}" dpkg --add-architecture arm64
  apt_update
fi
if ! apt-cache show busybox-static:arm64 >/dev/null 2>&1; then
  apt_update
fi

# 2. Host packages.
missing=()
for p in "${host_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-hil-deps: installing ${missing[*]}"
  apt_update
  "${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# 3. The arm64 kernel: the newest linux-image-6.1.0-N-arm64 (unsigned) the lists offer.
kernel_pkg=$(apt-cache search --names-only '^linux-image-6\.1\.0-[0-9]+-arm64$' 2>/dev/null |
             awk '{print $1}' | sort -V | tail -n 1)
[ -n "$kernel_pkg" ] || { echo "install-hil-deps: no linux-image-6.1.0-*-arm64 in the apt lists" >&2; exit 1; }
target_packages+=("$kernel_pkg")

# 4. Download (once) and unpack (once per .deb) the arm64 packages.
mkdir -p "$debs" "$sysroot"
for p in "${target_packages[@]}"; do
  ver=$(apt-cache policy "$p:arm64" | awk '/Candidate:/ {print $2}')
  [ -n "$ver" ] && [ "$ver" != "(none)" ] || { echo "install-hil-deps: $p:arm64 not available" >&2; exit 1; }
  stamp="$debs/.unpacked-$p-${ver//:/%3a}"
  [ -e "$stamp" ] && continue
  deb=$(ls "$debs/${p}_${ver//:/%3a}_arm64.deb" 2>/dev/null || true)
  if [ -z "$deb" ]; then
    echo "install-hil-deps: apt-get download $p:arm64=$ver"
    (cd "$debs" && apt-get download -qq -o APT::Sandbox::User=root "$p:arm64=$ver")
    deb="$debs/${p}_${ver//:/%3a}_arm64.deb"
  fi
  dpkg -x "$deb" "$sysroot"
  touch "$stamp"
done
echo "$kernel_pkg" >"$cache/kernel-package"

# 5. The -dev packages' .so links are absolute (/lib/...) in a few packages: make them relative
#    to the sysroot so that the cross linker finds them.
find "$sysroot/usr/lib/aarch64-linux-gnu" -maxdepth 1 -type l | while read -r l; do
  t=$(readlink "$l")
  case "$t" in
    /*) ln -sfn "$sysroot$t" "$l" ;;
  esac
done
echo "$want" >"$cache/ready"
echo "install-hil-deps: ready (sysroot $sysroot, kernel $kernel_pkg)"
