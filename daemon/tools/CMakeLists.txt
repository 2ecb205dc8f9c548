# envmap-render's command (render_command.h): a library of its own so that the suites run it in-process.
add_library(envmap_render_command STATIC render_command.cpp)
add_library(envmap::render_command ALIAS envmap_render_command)
target_include_directories(envmap_render_command PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(envmap_render_command PUBLIC envmap::gl envmap::geometry envmap::io PRIVATE envmap_warnings)

# envmap-render: renders the built-in scene for a pose to a PNG and prints the UV buffer summary.
add_executable(envmap-render envmap_render.cpp)
target_link_libraries(envmap-render PRIVATE envmap::render_command envmap::gl envmap::geometry CLI11::CLI11
                      envmap_version envmap_warnings)
install(TARGETS envmap-render RUNTIME DESTINATION bin)

# envmap-sky: the project's sample HDR sky panorama (scripts/dev run renders it); not installed.
add_executable(envmap-sky envmap_sky.cpp)
target_link_libraries(envmap-sky PRIVATE envmap::io CLI11::CLI11 envmap_warnings)
