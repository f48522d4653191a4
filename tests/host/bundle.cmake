# Tests of georef_host_bundle (the AT engine); synthetic blocks from bundle_test_block.hpp.
file(GLOB GEOREF_HOST_BUNDLE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_bundle_*.cpp)
foreach(source IN LISTS GEOREF_HOST_BUNDLE_TESTS)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE georef_host_bundle GTest::gtest GTest::gtest_main)
  # The library's private headers too (test_bundle_subtree_split: the tree's split).
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                             ${PROJECT_SOURCE_DIR}/host/src/bundle)
  georef_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS host)
endforeach()

# The benchmark against Ceres Solver (only the benchmark depends on Ceres).
if(GEOREF_BUILD_BENCHMARKS)
  find_package(Ceres QUIET)
endif()
if(GEOREF_BUILD_BENCHMARKS AND Ceres_FOUND)
  add_executable(bench_bundle ${CMAKE_CURRENT_SOURCE_DIR}/bench_bundle.cpp)
  target_link_libraries(bench_bundle PRIVATE georef_host_bundle Ceres::ceres)
  target_include_directories(bench_bundle PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  georef_warnings(bench_bundle)
  # A small block, georef and Ceres must agree: keeps the benchmark from rotting.
  add_test(NAME bench.bundle_smoke COMMAND bench_bundle --smoke)
  set_tests_properties(bench.bundle_smoke PROPERTIES LABELS bench TIMEOUT 120)
elseif(GEOREF_BUILD_BENCHMARKS)
  message(STATUS "host: Ceres not found (libceres-dev), bench_bundle not built")
endif()
