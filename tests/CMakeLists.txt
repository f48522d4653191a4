find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/core/test_*.cpp is one test program; its tests are registered one by one.
file(GLOB GEOREF_CORE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/test_*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/decode/test_*.cpp)
foreach(source IN LISTS GEOREF_CORE_TESTS)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE georef_core georef_sim GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE GEOREF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  georef_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS core)
endforeach()

# The fixed-memory proof: its own program, because it replaces the process's allocator.
add_executable(test_no_allocation alloc/test_no_allocation.cpp alloc/count_allocations.cpp)
target_link_libraries(test_no_allocation PRIVATE georef_core georef_sim)
georef_warnings(test_no_allocation)
add_test(NAME core.no_allocation_in_an_hour_of_flight COMMAND test_no_allocation)
set_tests_properties(core.no_allocation_in_an_hour_of_flight PROPERTIES LABELS core TIMEOUT 600)

if(GEOREF_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(bench_core bench/bench_core.cpp)
  target_link_libraries(bench_core PRIVATE georef_core georef_sim benchmark::benchmark)
  georef_warnings(bench_core)
  # The benchmark program must run (briefly) in the test suite so that it cannot rot.
  add_test(NAME bench.core_smoke COMMAND bench_core --benchmark_min_time=0.01)
  set_tests_properties(bench.core_smoke PROPERTIES LABELS bench)

  # The platform's floor for the daemon's CPU share: the cost of a wake-up (docs/performance.md).
  add_executable(bench_wakeup_floor bench/bench_wakeup_floor.cpp)
  georef_warnings(bench_wakeup_floor)
  add_test(NAME bench.wakeup_floor_smoke COMMAND bench_wakeup_floor 50 --seconds 1)
  set_tests_properties(bench.wakeup_floor_smoke PROPERTIES LABELS bench)

  add_executable(bench_decoders bench/bench_decoders.cpp)
  target_link_libraries(bench_decoders PRIVATE georef_core benchmark::benchmark)
  target_compile_definitions(bench_decoders PRIVATE GEOREF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  georef_warnings(bench_decoders)
endif()

# core/ source stays freestanding (headers and calls a link check cannot see).
add_test(NAME core.is_freestanding
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_core_freestanding.sh ${PROJECT_SOURCE_DIR}/core)
set_tests_properties(core.is_freestanding PROPERTIES LABELS core)

# Firmware pieces that need no hardware (the EO log format so far).
file(GLOB GEOREF_FIRMWARE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/firmware/test_*.cpp)
foreach(source IN LISTS GEOREF_FIRMWARE_TESTS)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE georef_eo_io georef_recorder georef_pipeline GTest::gtest
                                        GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/firmware/src)  # internals
  target_compile_definitions(${name} PRIVATE GEOREF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  georef_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS firmware)
endforeach()

# The quick start's main job keeps working: every bundled exposure gets a pose, within 0.1 mm of
# the simulator's truth (the clock model's +-1 us at 70 m/s), and the attitude within 0.04 mgon.
# The program exits 1 when an exposure has no pose or a bound is exceeded; with
# PASS_REGULAR_EXPRESSION CTest ignores the exit code, so the command prints it and the
# expression requires "exit status 0".
add_test(NAME sample.replay_bundled_flight
         COMMAND bash -c [=["$@"; status=$?; echo "exit status $status"; exit $status]=]
                 replay_bundled_flight $<TARGET_FILE:georef-replay-sample>
                 ${PROJECT_SOURCE_DIR}/data/sample --out ${CMAKE_CURRENT_BINARY_DIR}/sample-replay
                 --max-mm 0.1 --max-mgon 0.04)
set_tests_properties(sample.replay_bundled_flight PROPERTIES LABELS sample
  PASS_REGULAR_EXPRESSION "44 EO records, 44 with pose.*worst projection centre 0\\.0[0-9][0-9] mm, worst attitude 0\\.0[0-3][0-9]+ mgon.*exit status 0")

# Tools' helpers (capture files, CSV tables).
file(GLOB GEOREF_TOOLS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_*.cpp)
list(FILTER GEOREF_TOOLS_TESTS EXCLUDE REGEX "test_georef_cli\\.cpp$")  # runs the program: below
foreach(source IN LISTS GEOREF_TOOLS_TESTS)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE georef_tools_common GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE GEOREF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  georef_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS tools)
endforeach()

# The georef program end to end (tests/tools/test_georef_cli.cpp): damaged captures decoded and
# replayed up to the damage, outputs kept when a command fails, one-line errors and exit codes.
add_executable(test_georef_cli tools/test_georef_cli.cpp)
target_link_libraries(test_georef_cli PRIVATE GTest::gtest GTest::gtest_main)
target_include_directories(test_georef_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_georef_cli PRIVATE GEOREF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  GEOREF_GEOREF_EXE="$<TARGET_FILE:georef>" GEOREF_SIMSTREAM_EXE="$<TARGET_FILE:georef-simstream>"
  GEOREF_CLI_CALIBRATION=$<BOOL:${GEOREF_BUILD_CALIBRATION}>)
add_dependencies(test_georef_cli georef georef-simstream)
georef_warnings(test_georef_cli)
gtest_discover_tests(test_georef_cli DISCOVERY_TIMEOUT 60 PROPERTIES LABELS tools)

# A command whose output must match REGEX and whose exit code must be 0: with
# PASS_REGULAR_EXPRESSION alone CTest ignores the exit code, so the command prints it.
function(georef_cli_test name label regex)
  add_test(NAME ${name}
           COMMAND bash -c [=["$@"; status=$?; echo "exit status $status"; exit $status]=]
                   ${name} ${ARGN})
  set_tests_properties(${name} PROPERTIES LABELS ${label}
                       PASS_REGULAR_EXPRESSION "${regex}.*exit status 0")
endfunction()

# `georef decode` on real captures (skipped where ../shared is absent: the command exits 1).
set(GEOREF_FIXTURES_DIR ${PROJECT_SOURCE_DIR}/../shared/fixtures)
if(EXISTS ${GEOREF_FIXTURES_DIR})
  georef_cli_test(decode.cli_novatel_binary decode
                  "novatel-binary +28740 +0 +284 +0 +0 +12 +0 +0 +272"
                  $<TARGET_FILE:georef> decode ${GEOREF_FIXTURES_DIR}/novatel/oem7_ins1.gps
                  --counters-only)
  georef_cli_test(decode.cli_applanix_pcap decode "241 packets.*applanix +262996 +0 +2973 +0"
                  $<TARGET_FILE:georef> decode
                  ${GEOREF_FIXTURES_DIR}/applanix/clearpath_basic_data_smoke.pcap
                  --protocol applanix --counters-only)
  add_test(NAME decode.cli_rejects_unknown_protocol
           COMMAND georef decode ${GEOREF_FIXTURES_DIR}/nmea/gpsd_rst39.log --protocol sirf)
  set_tests_properties(decode.cli_rejects_unknown_protocol PROPERTIES LABELS decode WILL_FAIL TRUE)
  # Replay of a raw capture with events from a CSV: the 1 Hz INSPVAS log needs a 1.1 s gap limit.
  georef_cli_test(replay.cli_novatel_capture_with_event_csv replay
    "243 navigation samples \\(0 rejected, 0 implausible, 0 records off the time line\\), 2 marks.*2 EO records, 2 with pose"
    $<TARGET_FILE:georef> replay ${GEOREF_FIXTURES_DIR}/novatel/oem7_ins1.gps
    --origin 51.15,-114.03 --events ${CMAKE_CURRENT_SOURCE_DIR}/data/oem7_ins1_events.csv
    --max-gap-ms 1100 -o ${CMAKE_CURRENT_BINARY_DIR}/replay_oem7_ins1_eo.csv)
else()
  message(STATUS "../shared/fixtures not found: the decode CLI tests are not registered")
endif()
add_subdirectory(hal)
add_subdirectory(sim)
# The host's tests are long to build (Eigen, CHOLMOD) and run under ASan; the sanitize preset
# leaves them to the debug pass.
option(GEOREF_BUILD_HOST_TESTS "Build the host calibration tests" ON)
if(GEOREF_BUILD_HOST_TESTS AND GEOREF_BUILD_CALIBRATION)
  add_subdirectory(host)
endif()
add_subdirectory(daemon)
add_subdirectory(player)
# `cmake --install` into a scratch prefix (cmake/GeorefInstall.cmake): every file where the unit,
# udev, systemd-sysusers and systemd-tmpfiles look for it, the unit's binary and documentation
# paths present in the tree, the unit accepted by systemd-analyze verify, and the installed
# programs run. (Only in host builds: the players
# and the command line are installed with it.)
if(GEOREF_BUILD_HOST)
  add_test(NAME install.layout
           COMMAND bash -c [=[
set -u
B=$1
W=$2
fail() {
  echo "FAIL: $*"
  exit 1
}
rm -rf "$W" || fail rm
cmake --install "$B" --prefix "$W/usr" > "$W.log" 2>&1 || { cat "$W.log"; fail "cmake --install"; }
for f in usr/bin/georefd usr/bin/georef usr/bin/georef-play usr/bin/georef-simstream \
         usr/lib/systemd/system/georefd.service usr/lib/udev/rules.d/99-georef.rules \
         usr/lib/sysusers.d/georef.conf usr/lib/tmpfiles.d/georef.conf \
         usr/share/doc/georef/georefd.md usr/share/doc/georef/README.md \
         usr/share/doc/georef/examples/georefd.toml; do
  [ -e "$W/$f" ] || fail "missing $f"
done
unit="$W/usr/lib/systemd/system/georefd.service"
for path in $(sed -n -e 's|^ExecStart=\(/[^ ]*\).*|\1|p' -e 's|^Documentation=file://\(/.*\)|\1|p' "$unit"); do
  [ -e "$W$path" ] || fail "the unit names $path, not installed"
done
grep -q '^u georef ' "$W/usr/lib/sysusers.d/georef.conf" || fail "sysusers: no georef user"
grep -q '^g gpio ' "$W/usr/lib/sysusers.d/georef.conf" || fail "sysusers: no gpio group"
# The unit's syntax and keys (systemd-analyze warns on stderr and still exits 0: any output
# fails), with its commands pointed into the scratch tree.
if command -v systemd-analyze > /dev/null; then
  sed "s|/usr/bin/|$W/usr/bin/|g" "$unit" > "$W/georefd.service"
  out=$(systemd-analyze verify "$W/georefd.service" 2>&1) || fail "systemd-analyze verify: $out"
  [ -z "$out" ] || fail "systemd-analyze verify: $out"
else
  echo "systemd-analyze absent: the unit's syntax is not verified"
fi
"$W/usr/bin/georefd" --help > /dev/null || fail "installed georefd does not run"
"$W/usr/bin/georef" --version | grep -q georef || fail "installed georef does not run"
echo ok
]=] install_layout ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/install-layout)
  set_tests_properties(install.layout PROPERTIES LABELS install TIMEOUT 120)
endif()

# The kept list of mutations (tests/mutation/mutations.toml, run by scripts/mutate.py) still
# applies to the code: each fault's text occurs exactly once in its file, so the list cannot rot
# silently as the code changes.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND AND Python3_VERSION VERSION_GREATER_EQUAL 3.11)
  add_test(NAME mutation.list_applies
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/mutate.py --check)
  set_tests_properties(mutation.list_applies PROPERTIES LABELS mutation)
endif()
