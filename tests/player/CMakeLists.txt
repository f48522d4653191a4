# The hardware-in-the-loop players (tools/player): simstream's recording, and georef-play into a
# pty, FIFOs and an edge FIFO with injected faults. Added by tests/CMakeLists.txt.
find_package(GTest REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
include(GoogleTest)

add_executable(test_player test_player.cpp)
target_link_libraries(test_player PRIVATE georef_player georef_recorder georef_sim georef_hal
                                          nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_compile_definitions(test_player PRIVATE GEOREF_PLAY="$<TARGET_FILE:georef-play>"
                                               GEOREF_SIMSTREAM="$<TARGET_FILE:georef-simstream>")
add_dependencies(test_player georef-play georef-simstream)
georef_warnings(test_player)
# The tests that bound the player's pacing (lateness of bytes and edges, in milliseconds) run alone:
# beside two CPU-bound tests on this 2-core machine the scheduler alone made the player's own
# writes 8 ms late at p99 (the pty test's bound is 10 ms). The others run in parallel as usual.
set(GEOREF_PLAYER_PACING_TESTS
    "Player.PtyDeliversTheRecordedBytesOnSchedule:Player.EdgeFifoCarriesEveryEdgeAtItsExactMappedTime:Player.UnplugHangsUpAndTheReopenedLinkCarriesTheRest:Player.RawCaptureIsPacedAtTheBaudRate")
gtest_discover_tests(test_player DISCOVERY_TIMEOUT 60 TEST_FILTER "-${GEOREF_PLAYER_PACING_TESTS}"
                     PROPERTIES LABELS player TIMEOUT 60)
gtest_discover_tests(test_player DISCOVERY_TIMEOUT 60 TEST_FILTER "${GEOREF_PLAYER_PACING_TESTS}"
                     PROPERTIES LABELS player TIMEOUT 60 RUN_SERIAL TRUE)

# End to end: a simstream recording through `georef replay` (camera line 0, PPS line 1) gives a
# posed EO record for every exposure.
set(GEOREF_SIMSTREAM_DIR ${CMAKE_CURRENT_BINARY_DIR}/simstream-replay)
add_test(NAME player.simstream_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${GEOREF_SIMSTREAM_DIR})
add_test(NAME player.simstream_make
         COMMAND georef-simstream --begin-s 20 --duration-s 60 --out ${GEOREF_SIMSTREAM_DIR})
add_test(NAME player.simstream_replay
         COMMAND georef replay ${GEOREF_SIMSTREAM_DIR}/flight.grec --origin 45.2,9.15
                 --camera-delay-ms 2 --exposure-ms 3 -o ${GEOREF_SIMSTREAM_DIR}/eo.csv)
set_tests_properties(player.simstream_clean PROPERTIES LABELS player FIXTURES_SETUP simstream_dir)
set_tests_properties(player.simstream_make PROPERTIES LABELS player FIXTURES_REQUIRED simstream_dir
                                                      FIXTURES_SETUP simstream_rec)
set_tests_properties(player.simstream_replay PROPERTIES LABELS player
  FIXTURES_REQUIRED simstream_rec PASS_REGULAR_EXPRESSION "30 marks.*30 EO records, 30 with pose")
