add_subdirectory(geometry)
add_subdirectory(io)
add_subdirectory(gl)
add_subdirectory(tools)
