find_package(nlohmann_json 3 REQUIRED)

# Simulated flights (truth beside the streams), used by tests, benchmarks and the sample.
file(GLOB GEOREF_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
add_library(georef_sim STATIC ${GEOREF_SIM_SOURCES})
target_include_directories(georef_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(georef_sim PUBLIC georef_core)
georef_warnings(georef_sim)

# Small helpers of the command-line tools (capture files; CSV tables are in georef_host_project).
add_library(georef_tools_common STATIC common/capture_file.cpp)
target_include_directories(georef_tools_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
georef_warnings(georef_tools_common)

# The bundled sample flight: its generator and its replay (the quick start's main job).
add_executable(georef-make-sample sample/make_sample.cpp)
target_link_libraries(georef-make-sample PRIVATE georef_sim nlohmann_json::nlohmann_json)
georef_warnings(georef-make-sample)

add_executable(georef-replay-sample sample/replay_sample.cpp)
target_link_libraries(georef-replay-sample PRIVATE georef_core georef_eo_io georef_tools_common
                                                   georef_host_tables nlohmann_json::nlohmann_json)
georef_warnings(georef-replay-sample)

# The host command line: decode and replay always; simulate, at, calibrate, evaluate and
# experiment with the calibration (GEOREF_BUILD_CALIBRATION; main.cpp sees GEOREF_CLI_CALIBRATION).
find_package(CLI11 REQUIRED)
add_executable(georef georef/main.cpp georef/cli_errors.cpp georef/decode_command.cpp
                      georef/replay_command.cpp georef/recorded_setup.cpp)
target_include_directories(georef PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(georef PRIVATE georef_core georef_recording_replay georef_eo_io georef_daemon_config
                                     georef_tools_common georef_host_tables CLI11::CLI11
                                     nlohmann_json::nlohmann_json)
target_sources(georef PRIVATE georef/eo_command.cpp)
target_link_libraries(georef PRIVATE georef_host_trajectory)
if(GEOREF_BUILD_CALIBRATION)
  target_sources(georef PRIVATE georef/simulate_command.cpp georef/command_tail.cpp
                                georef/at_command.cpp georef/calibrate_command.cpp
                                georef/evaluate_command.cpp
                                georef/experiment_command.cpp georef/import_command.cpp
                                georef/export_command.cpp georef/tag_command.cpp
                                georef/montecarlo_command.cpp)
  target_link_libraries(georef PRIVATE georef_host_project georef_host_calibration
                                       georef_host_interchange georef_host_tagging)
  target_compile_definitions(georef PRIVATE GEOREF_CLI_CALIBRATION=1)
endif()
georef_warnings(georef)
add_subdirectory(player)

# An EO log against a simulated flight's truth (the quick start's check).
add_executable(georef-compare-truth sample/compare_truth.cpp)
target_link_libraries(georef-compare-truth PRIVATE georef_core georef_host_tables CLI11::CLI11)
georef_warnings(georef-compare-truth)
