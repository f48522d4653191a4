# georef_host_eo: the EO files as one neutral list of camera orientations
# (host/interchange/eo_source.hpp): an AT's eo.csv or a georefd EO log, read for the exporters and
# for the tagging. Built in every host build; needs the tables only.
add_library(georef_host_eo STATIC ${CMAKE_CURRENT_SOURCE_DIR}/src/interchange/eo_source.cpp)
target_link_libraries(georef_host_eo PUBLIC georef_host_tables)
georef_warnings(georef_host_eo)
