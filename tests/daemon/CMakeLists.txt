# georefd: its configuration, outputs and the real binary end to end (added by tests/CMakeLists.txt).
find_package(GTest REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
include(GoogleTest)

# The hardware-in-the-loop twin of a camera (test_georefd_images).
include(${CMAKE_CURRENT_SOURCE_DIR}/fake_camera.cmake)

file(GLOB GEOREF_DAEMON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(source IN LISTS GEOREF_DAEMON_TESTS)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE georef_daemon georef_sim nlohmann_json::nlohmann_json GTest::gtest
                                          GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_compile_definitions(${name} PRIVATE
    GEOREF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GEOREF_BINARY_DIR="${PROJECT_BINARY_DIR}"
    GEOREFD_PATH="$<TARGET_FILE:georefd>"
    GEOREF_SIMSTREAM_PATH="$<TARGET_FILE:georef-simstream>"
    GEOREF_PLAY_PATH="$<TARGET_FILE:georef-play>"
    GEOREF_CLI_PATH="$<TARGET_FILE:georef>"
    GEOREFD_ALLOC_COUNT_PATH="$<TARGET_FILE:georefd-alloc-count>"
    GEOREF_FAKE_CAMERA_PATH="$<TARGET_FILE:georef-fake-camera>")
  # The binaries these tests run.
  add_dependencies(${name} georefd georefd-alloc-count georef-simstream georef-play georef
                           georef-fake-camera)
  georef_warnings(${name})
  if(name STREQUAL "test_georefd_images_kill")
    # It reads the sidecars with exiv2; its fsync'ed rewrites of 4 MB images would stall the other
    # daemon tests' recorders (as test_tagging_kill's did): alone.
    target_link_libraries(${name} PRIVATE PkgConfig::EXIV2)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS daemon RUN_SERIAL TRUE)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS daemon)
  endif()
endforeach()

# georefd with every heap allocation counted (the steady state must have none). Not under ASan,
# which owns malloc (operator new is still counted there).
add_executable(georefd-alloc-count ${PROJECT_SOURCE_DIR}/firmware/daemon/main.cpp
                                   alloc_count_shim.cpp ${CMAKE_CURRENT_SOURCE_DIR}/../alloc/count_allocations.cpp)
target_include_directories(georefd-alloc-count PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(georefd-alloc-count PRIVATE georef_daemon CLI11::CLI11)
georef_warnings(georefd-alloc-count)
