# georef_host_bundle: the least-squares engine of the host -- bundle block adjustment (AT) with
# covariances, and forward intersection (docs/adjustment.md). CHOLMOD (libsuitesparse-dev)
# factorises the reduced camera system; AMD orders it.
find_path(GEOREF_CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(GEOREF_CHOLMOD_LIBRARY cholmod REQUIRED)
find_library(GEOREF_AMD_LIBRARY amd REQUIRED)
find_library(GEOREF_SUITESPARSECONFIG_LIBRARY suitesparseconfig REQUIRED)

add_library(georef_host_bundle STATIC
  ${CMAKE_CURRENT_SOURCE_DIR}/src/bundle/pose.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/bundle/navigation.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/bundle/problem.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/bundle/forward_intersection.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/bundle/diagnostics.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/bundle/reduced_system.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/bundle/subtree_split.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/bundle/solver.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/bundle/solver_setup.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/bundle/solver_linearize.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/bundle/solver_iteration.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/bundle/solver_results.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/bundle/solver_covariance.cpp)
find_package(Threads REQUIRED)
target_link_libraries(georef_host_bundle PUBLIC georef_host_model Eigen3::Eigen
                      PRIVATE Threads::Threads ${GEOREF_CHOLMOD_LIBRARY} ${GEOREF_AMD_LIBRARY}
                              ${GEOREF_SUITESPARSECONFIG_LIBRARY})
target_include_directories(georef_host_bundle SYSTEM PRIVATE ${GEOREF_CHOLMOD_INCLUDE_DIR})
georef_warnings(georef_host_bundle)
