# Hardware-in-the-loop players for the daemon tests (docs/player.md): georef-simstream writes a
# simulated flight as a recording, georef-play plays a recording or capture into a pty or FIFO.
add_library(georef_player STATIC simstream.cpp)
target_include_directories(georef_player PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(georef_player PUBLIC georef_sim georef_recorder nlohmann_json::nlohmann_json)
georef_warnings(georef_player)

add_executable(georef-simstream simstream_main.cpp)
target_link_libraries(georef-simstream PRIVATE georef_player CLI11::CLI11)
georef_warnings(georef-simstream)

add_executable(georef-play play_main.cpp)
target_link_libraries(georef-play PRIVATE georef_recorder georef_tools_common georef_hal CLI11::CLI11
                                          nlohmann_json::nlohmann_json)
georef_warnings(georef-play)
