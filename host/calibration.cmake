# georef_host_calibration: the system calibration of the seed paper on top of the bundle
# adjustment -- the project's AT, the two-step method, the evaluation of a calibration at the
# check points and the HTML report (docs/calibration.md).
add_library(georef_host_calibration STATIC
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/at.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/data_snooping.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/gross_errors.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/correlation_check.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/noise_model_estimate.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/monte_carlo.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/two_step.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/navigation_errors.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/mount_estimate.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/two_step_corr.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/one_step.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/evaluate.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/report.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/methods.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/plausibility.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/experiment_plan.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/experiment_run.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/experiment_format.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/experiment_write.cpp)
target_link_libraries(georef_host_calibration PUBLIC georef_host_bundle georef_host_project)
georef_warnings(georef_host_calibration)

# The experiment plan is TOML (toml++, as georefd's configuration; docs/experiment.md).
find_package(PkgConfig REQUIRED)
pkg_check_modules(georef_tomlplusplus REQUIRED IMPORTED_TARGET GLOBAL tomlplusplus)
target_link_libraries(georef_host_calibration PRIVATE PkgConfig::georef_tomlplusplus)

