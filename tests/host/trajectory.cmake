# georef_host_trajectory and `georef eo` (docs/trajectories.md): each test_trajectory_*.cpp is one
# test program. The Applanix fixtures come from ../shared/fixtures/interchange/applanix_sbet
# (tests skip loudly where they are absent); the end-to-end test runs the georef tool and checks
# it against GeographicLib.
file(GLOB GEOREF_TRAJECTORY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_trajectory_*.cpp)
foreach(source ${GEOREF_TRAJECTORY_TESTS})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE georef_host_trajectory GeographicLib::GeographicLib
                                        GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    GEOREF_FIXTURES_DIR="${GEOREF_FIXTURES_DIR}"
    GEOREF_GEOREF_EXE="$<TARGET_FILE:georef>"
    GEOREF_REPLAY_SAMPLE_EXE="$<TARGET_FILE:georef-replay-sample>"
    GEOREF_SAMPLE_DIR="${PROJECT_SOURCE_DIR}/data/sample")
  # The command-line tests run the tools: build them with them.
  add_dependencies(${name} georef georef-replay-sample)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  georef_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS host)
endforeach()
# The recording-events test writes a georefd-like recording (the recorder), decodes its
# navigation, and takes its flight from the simulator.
target_link_libraries(test_trajectory_recording_events PRIVATE georef_recorder)
target_compile_definitions(test_trajectory_recording_events PRIVATE
  GEOREF_SIMSTREAM_EXE="$<TARGET_FILE:georef-simstream>")
add_dependencies(test_trajectory_recording_events georef-simstream)
