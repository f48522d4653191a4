# hal tests (added by tests/CMakeLists.txt).
find_package(GTest REQUIRED)
include(GoogleTest)

function(georef_hal_test name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE GEOREF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  georef_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS hal)
endfunction()

# Real descriptors: pipes, files, a pty pair with a paced fixture; the reopen state machine.
georef_hal_test(test_hal_streams test_backoff.cpp test_fd_stream.cpp test_pty_playback.cpp)
target_link_libraries(test_hal_streams PRIVATE georef_hal GTest::gtest GTest::gtest_main)

# TCP and UDP streams on loopback with the real captures (pcap/pcapng read by the tools' reader).
if(TARGET georef_tools_common)
  georef_hal_test(test_hal_network test_network_streams.cpp)
  target_link_libraries(test_hal_network PRIVATE georef_hal georef_tools_common GTest::gtest
                                                 GTest::gtest_main)
endif()

# libserialport against this machine: enumeration and its refusals.
georef_hal_test(test_hal_serial test_serial.cpp)
target_link_libraries(test_hal_serial PRIVATE georef_hal GTest::gtest GTest::gtest_main)

# PPS: sequence bookkeeping and the kernel API's error paths (no /dev/pps here).
georef_hal_test(test_hal_pps test_pps.cpp)
target_link_libraries(test_hal_pps PRIVATE georef_hal GTest::gtest GTest::gtest_main)

# GPIO through a fake of the libgpiod v1 functions hal calls. Linked WITHOUT libgpiod, so every
# libgpiod call the backend makes must be in the fake or the link fails.
if(GEOREF_HAL_GPIOD_API EQUAL 1)
  georef_hal_test(test_hal_gpio test_gpio_edges.cpp test_edge_gate.cpp fake_gpiod.cpp)
  target_include_directories(test_hal_gpio PRIVATE
                             $<TARGET_PROPERTY:PkgConfig::libgpiod,INTERFACE_INCLUDE_DIRECTORIES>)
  target_link_libraries(test_hal_gpio PRIVATE georef_hal_gpio GTest::gtest GTest::gtest_main)
else()
  message(STATUS "hal: the libgpiod fake covers the v1 API only; test_hal_gpio not built")
endif()
