# Firmware: what flies. So far the EO log format and the pipeline shared by the daemon, replay and
# the hardware-in-the-loop tests.
add_library(georef_eo_io STATIC src/eo_csv.cpp src/eo_jsonl.cpp src/text_row.cpp)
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

# [images] (tagging in flight, docs/tagging.md) needs the host's tagging library (exiv2, PROJ):
# on in every build with the host side, off in the on-board cross build (there a configuration
# with [images] is refused at start).
if(GEOREF_BUILD_HOST)
  set(georef_images_default ON)
else()
  set(georef_images_default OFF)
endif()
option(GEOREF_DAEMON_IMAGES "georefd tags images in flight ([images]; needs GEOREF_BUILD_HOST)"
       ${georef_images_default})
if(GEOREF_DAEMON_IMAGES AND NOT GEOREF_BUILD_HOST)
  message(FATAL_ERROR "GEOREF_DAEMON_IMAGES needs GEOREF_BUILD_HOST (the tagging library)")
endif()
if(GEOREF_DAEMON_IMAGES)
  set(georef_image_tagger src/image_tagger.cpp)
else()
  set(georef_image_tagger src/image_tagger_off.cpp)
endif()
add_library(georef_daemon STATIC src/daemon.cpp src/edge_fifo.cpp src/eo_log.cpp
                                 src/live_feed.cpp ${georef_image_tagger})
target_link_libraries(georef_daemon PUBLIC georef_daemon_config georef_eo_io georef_recorder
                                    georef_hal PRIVATE PkgConfig::libsystemd)
if(GEOREF_DAEMON_IMAGES)
  # The tagger's thread (std::thread) and the host libraries it runs.
  find_package(Threads REQUIRED)
  target_link_libraries(georef_daemon PRIVATE georef_host_tagging georef_host_tables
                                              Threads::Threads)
endif()
georef_warnings(georef_daemon)

add_executable(georefd daemon/main.cpp)
target_link_libraries(georefd PRIVATE georef_daemon CLI11::CLI11)
georef_warnings(georefd)
