# georef-fake-camera: the hardware-in-the-loop twin of a camera for the daemon tests. It sits
# between georef-play and georefd on the edge FIFO, forwards every edge line, and at each camera
# pulse writes a tagged JPEG into an image folder, stamped with its own (offset) clock.
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(EXIV2 REQUIRED IMPORTED_TARGET exiv2)

add_executable(georef-fake-camera ${CMAKE_CURRENT_SOURCE_DIR}/fake_camera.cpp)
target_link_libraries(georef-fake-camera PRIVATE CLI11::CLI11 PkgConfig::EXIV2)
georef_warnings(georef-fake-camera)
