add_subdirectory(geometry)
add_subdirectory(gl)
add_subdirectory(tools)
