# envmap-render: renders the built-in scene for a pose to a PNG and prints the UV buffer summary.
add_executable(envmap-render envmap_render.cpp)
target_link_libraries(envmap-render PRIVATE envmap::gl envmap::geometry CLI11::CLI11 envmap_version envmap_warnings)
install(TARGETS envmap-render RUNTIME DESTINATION bin)

# envmap-sky: the project's sample HDR sky panorama (scripts/dev run renders it); not installed.
add_executable(envmap-sky envmap_sky.cpp)
target_link_libraries(envmap-sky PRIVATE envmap::io CLI11::CLI11 envmap_warnings)
