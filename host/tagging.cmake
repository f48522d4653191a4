# georef_host_tagging: EO onto the images (docs/tagging.md): the tag values (EXIF GPS, Pix4D's XMP
# Camera angles, georef's XMP namespace), writing them with exiv2 (sidecar or embedded,
# atomically), reading capture times, and pairing exposures with image files, after the flight
# (`georef tag`) and in it (live_pairing, for georefd's [images]). Needs no calibration.
file(GLOB GEOREF_TAGGING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/tagging/*.cpp)
add_library(georef_host_tagging STATIC ${GEOREF_TAGGING_SOURCES})
find_package(PkgConfig REQUIRED)
pkg_check_modules(EXIV2 REQUIRED IMPORTED_TARGET exiv2)
target_link_libraries(georef_host_tagging PUBLIC georef_host_eo georef_host_crs PkgConfig::EXIV2)
georef_warnings(georef_host_tagging)
