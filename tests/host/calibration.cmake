# Tests of georef_host_calibration (AT glue, two-step, evaluation, report) and of the `georef at`,
# `georef calibrate` and `georef evaluate` commands.
file(GLOB GEOREF_HOST_CALIBRATION_TESTS CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/test_calibration_*.cpp)
foreach(source IN LISTS GEOREF_HOST_CALIBRATION_TESTS)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE georef_host_calibration GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  georef_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS host TIMEOUT 300)
endforeach()

# The commands end to end: good runs, bad inputs (one-line errors, nothing written).
add_test(NAME calibration.cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report/check_cli.sh
         $<TARGET_FILE:georef> ${CMAKE_CURRENT_BINARY_DIR}/calibration-cli)
set_tests_properties(calibration.cli PROPERTIES LABELS host TIMEOUT 300)
# report.html in a real browser (Debian's chromium, headless); SKIPPED (77) without chromium.
add_test(NAME calibration.report_chromium COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report/check_cli.sh
         $<TARGET_FILE:georef> ${CMAKE_CURRENT_BINARY_DIR}/calibration-report report)
set_tests_properties(calibration.report_chromium PROPERTIES LABELS host TIMEOUT 300
                     SKIP_RETURN_CODE 77)
