# georef_host_interchange: the user's world in and out (docs/interchange.md): importers (ODM,
# COLMAP, Metashape, Pix4D, PATB), exporters, the pixel and distortion conventions. Host side
# only: core/ stays freestanding. The CRS (crs.cpp) is georef_host_crs (crs.cmake), below the
# project folder; the EO files (eo_source.cpp) are georef_host_eo (eo_source.cmake).
find_package(pugixml REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(EXIV2 REQUIRED IMPORTED_TARGET exiv2)
file(GLOB GEOREF_INTERCHANGE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/interchange/*.cpp)
list(FILTER GEOREF_INTERCHANGE_SOURCES EXCLUDE REGEX "/(crs|eo_source)\\.cpp$")
add_library(georef_host_interchange STATIC ${GEOREF_INTERCHANGE_SOURCES})
target_link_libraries(georef_host_interchange PUBLIC georef_host_project georef_host_crs georef_host_eo
                                                     pugixml::pugixml
                                                     PkgConfig::EXIV2)
georef_warnings(georef_host_interchange)
