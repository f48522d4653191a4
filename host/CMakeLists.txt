# host: the ground-side calibration (see README.md). Uses core for every frame and rotation.
# One header-only interface for the shared camera model; each part has its own cmake file so that
# the libraries can grow independently:
#   georef_host_bundle   photogrammetric model, least-squares engine, AT, covariances (bundle.cmake)
#   georef_host_tables   CSV tables and atomic writes (project.cmake; also without the calibration)
#   georef_host_project  the calibration project folder: reading, validating, writing; the
#                        calibration-flight simulator (project.cmake)
add_library(georef_host_model INTERFACE)
target_include_directories(georef_host_model INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(georef_host_model INTERFACE georef_core)

# With GEOREF_BUILD_CALIBRATION off only the tables are built (project.cmake returns early).
include(${CMAKE_CURRENT_SOURCE_DIR}/project.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/trajectory.cmake)
# The CRS, the EO files and the tagging are built in every host build: georefd tags images in
# flight with them ([images], firmware/CMakeLists.txt), also in the sanitizer build.
include(${CMAKE_CURRENT_SOURCE_DIR}/crs.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/eo_source.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/tagging.cmake)
if(GEOREF_BUILD_CALIBRATION)
  target_link_libraries(georef_host_project PUBLIC georef_host_crs)
  include(${CMAKE_CURRENT_SOURCE_DIR}/bundle.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/calibration.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/interchange.cmake)
endif()

# The host's numerical libraries are optimised in Debug builds too (-O2 with the debug info and
# assertions kept): Eigen's fixed-size kernels are ~30x slower at -O0, which made the adjustment
# tests (Monte Carlo, simulated blocks) take minutes instead of seconds.
# (Not in the sanitizer build, which does not run the host tests and only needs the libraries
# for the georef tool: -O0 compiles faster there.)
if(CMAKE_BUILD_TYPE STREQUAL "Debug" AND NOT GEOREF_SANITIZE)
  foreach(target georef_host_tables georef_host_bundle georef_host_project georef_host_calibration
                 georef_host_crs georef_host_eo georef_host_interchange georef_host_tagging)
    if(TARGET ${target})
      target_compile_options(${target} PRIVATE -O2)
    endif()
  endforeach()
endif()
