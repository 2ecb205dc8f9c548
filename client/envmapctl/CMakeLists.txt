# envmapctl: the command-line client. Geometry is linked only for its OBJ loader (upload-mesh), io
# only to read the size of an HDR file's header (upload-env, upload-faces; the daemon decodes it).
file(GLOB ENVMAPCTL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(envmapctl ${ENVMAPCTL_SOURCES})
target_link_libraries(envmapctl PRIVATE envmapd::client envmap::geometry envmap::io CLI11::CLI11 envmap_version envmap_warnings)
# Find libenvmapd-client.so next to the binary's install tree.
set_target_properties(envmapctl PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS envmapctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
