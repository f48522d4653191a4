# Firmware: what flies. So far the EO log format and the pipeline shared by the daemon, replay and
# the hardware-in-the-loop tests.
add_library(georef_eo_io STATIC src/eo_csv.cpp src/eo_jsonl.cpp)
target_include_directories(georef_eo_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(georef_eo_io PUBLIC georef_core)
georef_warnings(georef_eo_io)

add_library(georef_pipeline STATIC src/pipeline.cpp)
target_include_directories(georef_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(georef_pipeline PUBLIC georef_core)
georef_warnings(georef_pipeline)
include(${CMAKE_CURRENT_SOURCE_DIR}/recorder.cmake)

# A recording through the pipeline (georef replay, tests).
add_library(georef_recording_replay STATIC src/recording_replay.cpp)
target_link_libraries(georef_recording_replay PUBLIC georef_pipeline georef_recorder)
georef_warnings(georef_recording_replay)

# The daemon: configuration (toml++), outputs, the event loop over the HAL, systemd.
find_package(PkgConfig REQUIRED)
pkg_check_modules(tomlplusplus REQUIRED IMPORTED_TARGET tomlplusplus)
pkg_check_modules(libsystemd REQUIRED IMPORTED_TARGET libsystemd)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

add_library(georef_calibration_file STATIC src/calibration_file.cpp)
target_include_directories(georef_calibration_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(georef_calibration_file PUBLIC georef_core
                                              PRIVATE nlohmann_json::nlohmann_json)
georef_warnings(georef_calibration_file)

add_library(georef_daemon_config STATIC src/daemon_config.cpp)
target_link_libraries(georef_daemon_config PUBLIC georef_pipeline georef_hal georef_calibration_file
                                           PRIVATE PkgConfig::tomlplusplus)
georef_warnings(georef_daemon_config)

add_library(georef_daemon STATIC src/daemon.cpp src/edge_fifo.cpp src/eo_log.cpp
                                 src/live_feed.cpp)
target_link_libraries(georef_daemon PUBLIC georef_daemon_config georef_eo_io georef_recorder
                                    georef_hal PRIVATE PkgConfig::libsystemd)
georef_warnings(georef_daemon)

add_executable(georefd daemon/main.cpp)
target_link_libraries(georefd PRIVATE georef_daemon CLI11::CLI11)
georef_warnings(georefd)
