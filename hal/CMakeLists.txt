# hal: moving bytes and edges (see README.md and docs/hal.md). core never links it.
#
# Three libraries so that the GPIO backend can be tested against a fake libgpiod without the
# real one on the link line (a missing fake function is then a link error, not a silent call
# into the real library):
#   georef_hal_base  clocks, error texts, back-off, the edge gate (no third-party library)
#   georef_hal_gpio  GpioEdgeSource + GpioPpsSource; compiled against gpiod.h, NOT linked to it
#   georef_hal       everything: streams (serial, fd, TCP, UDP), kernel PPS; links libserialport
#                    and libgpiod
find_package(PkgConfig REQUIRED)
pkg_check_modules(libserialport REQUIRED IMPORTED_TARGET GLOBAL libserialport)
pkg_check_modules(libgpiod REQUIRED IMPORTED_TARGET GLOBAL libgpiod)

# libgpiod 2 changed the whole API; Debian 12 has 1.6. The v2 backend is built when found but
# is untested here (no v2 on this machine, no GPIO chips at all).
if(libgpiod_VERSION VERSION_GREATER_EQUAL 2)
  set(GEOREF_HAL_GPIOD_API 2)
else()
  set(GEOREF_HAL_GPIOD_API 1)
endif()
set(GEOREF_HAL_GPIOD_API ${GEOREF_HAL_GPIOD_API} CACHE INTERNAL "libgpiod API used by hal")
message(STATUS "hal: libgpiod ${libgpiod_VERSION} (v${GEOREF_HAL_GPIOD_API} API), "
               "libserialport ${libserialport_VERSION}")

add_library(georef_hal_base STATIC src/clock.cpp src/error_text.cpp src/backoff.cpp
                                   src/edge_gate.cpp)
target_include_directories(georef_hal_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(georef_hal_base PUBLIC georef_core)
georef_warnings(georef_hal_base)

add_library(georef_hal_gpio STATIC src/gpio_edge_source.cpp src/gpio/v${GEOREF_HAL_GPIOD_API}.cpp
                                   src/pps_gpio.cpp)
target_include_directories(georef_hal_gpio PRIVATE
                           $<TARGET_PROPERTY:PkgConfig::libgpiod,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(georef_hal_gpio PUBLIC georef_hal_base)
georef_warnings(georef_hal_gpio)

add_library(georef_hal STATIC src/device_stream.cpp src/fd_stream.cpp src/serial_settings.cpp
                              src/serial_stream.cpp src/tcp_stream.cpp src/udp_stream.cpp
                              src/pps_kernel.cpp)
add_library(georef::hal ALIAS georef_hal)
# georef_hal_gpio before libgpiod: it is the one that needs it.
target_link_libraries(georef_hal PUBLIC georef_hal_base georef_hal_gpio PkgConfig::libgpiod
                                 PRIVATE PkgConfig::libserialport)
georef_warnings(georef_hal)
