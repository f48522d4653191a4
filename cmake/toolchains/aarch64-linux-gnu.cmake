# Cross build for a 64-bit Arm flight computer (Debian's aarch64-linux-gnu cross compiler).
# Used by the `arm64` preset and the hardware-in-the-loop test (docs/hil.md).
#
# The arm64 libraries georefd links (libgpiod, libserialport, GeographicLib, toml++, libsystemd
# and their run-time dependencies) come from a sysroot: Debian arm64 packages unpacked with
# `dpkg -x` by scripts/install-hil-deps.sh into /var/cache/georef-hil/sysroot (default), or "/" when
# the :arm64 packages are installed system-wide through multiarch. Set GEOREF_ARM64_SYSROOT
# (cache variable or environment) to choose. Header-only dependencies (Eigen, nlohmann_json,
# CLI11) are architecture-independent and come from the host's /usr.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

if(NOT GEOREF_ARM64_SYSROOT)
  if(DEFINED ENV{GEOREF_ARM64_SYSROOT})
    set(GEOREF_ARM64_SYSROOT "$ENV{GEOREF_ARM64_SYSROOT}")
  elseif(DEFINED ENV{GEOREF_HIL_CACHE})
    set(GEOREF_ARM64_SYSROOT "$ENV{GEOREF_HIL_CACHE}/sysroot")
  else()
    # Outside the checkout, so that a clean clone (CI) reuses it.
    set(GEOREF_ARM64_SYSROOT "/var/cache/georef-hil/sysroot")
  endif()
endif()
set(GEOREF_ARM64_SYSROOT "${GEOREF_ARM64_SYSROOT}" CACHE PATH "arm64 libraries (dpkg -x sysroot or /)")
# try_compile projects see the same sysroot.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES GEOREF_ARM64_SYSROOT)
set(ENV{GEOREF_ARM64_SYSROOT} "${GEOREF_ARM64_SYSROOT}")

if(NOT GEOREF_ARM64_SYSROOT STREQUAL "/")
  if(NOT EXISTS "${GEOREF_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu")
    message(FATAL_ERROR "aarch64 toolchain: no arm64 sysroot at ${GEOREF_ARM64_SYSROOT} "
                        "(run scripts/install-hil-deps.sh)")
  endif()
  # Libraries and their headers from the sysroot first, then the host's arch-independent /usr
  # (header-only packages, CMake config files). Programs always from the host.
  set(CMAKE_FIND_ROOT_PATH "${GEOREF_ARM64_SYSROOT};/")
  include_directories(SYSTEM "${GEOREF_ARM64_SYSROOT}/usr/include")
endif()
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# pkg-config: only the arm64 .pc files, paths re-rooted into the sysroot.
set(_georef_pc "${GEOREF_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig")
set(ENV{PKG_CONFIG_LIBDIR} "${_georef_pc}:${GEOREF_ARM64_SYSROOT}/usr/share/pkgconfig")
if(NOT GEOREF_ARM64_SYSROOT STREQUAL "/")
  set(ENV{PKG_CONFIG_SYSROOT_DIR} "${GEOREF_ARM64_SYSROOT}")
endif()

# Shared libraries' own dependencies (libsystemd0 -> libcap2, libgcrypt20, ...) at link time.
set(_georef_rl "${GEOREF_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu:${GEOREF_ARM64_SYSROOT}/lib/aarch64-linux-gnu")
set(CMAKE_EXE_LINKER_FLAGS_INIT "-Wl,-rpath-link,${_georef_rl}")
set(CMAKE_SHARED_LINKER_FLAGS_INIT "-Wl,-rpath-link,${_georef_rl}")
