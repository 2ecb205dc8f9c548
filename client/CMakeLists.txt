# envmapd clients: the C++ client library (installed, with a pkg-config file and a CMake package),
# envmapctl, the thin-client example and the Python module. The library depends on envmap::protocol
# only; envmapctl also uses geometry's OBJ loader.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# The ABI promise: while the project is at 0.x every minor release may change the protocol structs
# the API passes (0.3.0 added render's quality; 0.4.0 gave FrameImage the length of a padded memfd's
# image), so the SONAME carries major.minor (libenvmapd-client.so.0.4, Debian package
# libenvmapd-client0.4) and the CMake package accepts the
# same minor version only. From 1.0 on the major version alone.
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(ENVMAPD_CLIENT_SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  set(ENVMAPD_CLIENT_COMPATIBILITY SameMinorVersion)
else()
  set(ENVMAPD_CLIENT_SOVERSION ${PROJECT_VERSION_MAJOR})
  set(ENVMAPD_CLIENT_COMPATIBILITY SameMajorVersion)
endif()

file(GLOB ENVMAPD_CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(envmapd_client SHARED ${ENVMAPD_CLIENT_SOURCES})
add_library(envmapd::client ALIAS envmapd_client)
set_target_properties(envmapd_client PROPERTIES
  OUTPUT_NAME envmapd-client
  VERSION ${PROJECT_VERSION}
  SOVERSION ${ENVMAPD_CLIENT_SOVERSION}
  EXPORT_NAME client)
# The public headers use the protocol's message structs and common's Expected, so the protocol headers
# and common/expected.h are installed with them (under include/envmapd/, away from a generic "protocol/" directory) and the protocol's code is
# linked into the shared library: consumers need nothing else.
target_include_directories(envmapd_client PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/protocol/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/common/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/envmapd>)
target_compile_features(envmapd_client PUBLIC cxx_std_20)
# Whole archive: the installed protocol headers declare all of it (encode, validate, ...), so all of
# it must be in the shared library, not only what the client itself calls.
target_link_libraries(envmapd_client PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,envmap::protocol>" envmap_warnings)

install(TARGETS envmapd_client EXPORT envmapd_clientTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/envmapd DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/protocol/include/protocol DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/envmapd)
install(FILES ${PROJECT_SOURCE_DIR}/common/include/common/expected.h
  ${PROJECT_SOURCE_DIR}/common/include/common/mapped_region.h ${PROJECT_SOURCE_DIR}/common/include/common/render_modes.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/envmapd/common)
install(FILES ${PROJECT_SOURCE_DIR}/protocol/SPEC.md DESTINATION ${CMAKE_INSTALL_DOCDIR} RENAME PROTOCOL.md)

# find_package(envmapd_client) -> envmapd::client
install(EXPORT envmapd_clientTargets NAMESPACE envmapd:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/envmapd_client)
configure_package_config_file(envmapd_clientConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/envmapd_clientConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/envmapd_client)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/envmapd_clientConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY ${ENVMAPD_CLIENT_COMPATIBILITY})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/envmapd_clientConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/envmapd_clientConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/envmapd_client)

# pkg-config --cflags --libs envmapd-client. With relative install dirs (the usual case) every path
# is relative to the .pc file's own directory, so it holds whatever prefix the install uses.
if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
  set(ENVMAPD_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
  set(ENVMAPD_PC_LIBDIR "${CMAKE_INSTALL_LIBDIR}")
else()
  file(RELATIVE_PATH pc_to_prefix "/prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/prefix")
  string(REGEX REPLACE "/$" "" pc_to_prefix "${pc_to_prefix}")
  set(ENVMAPD_PC_PREFIX "\${pcfiledir}/${pc_to_prefix}")
  set(ENVMAPD_PC_LIBDIR "\${prefix}/${CMAKE_INSTALL_LIBDIR}")
endif()
if(IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
  set(ENVMAPD_PC_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
else()
  set(ENVMAPD_PC_INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
endif()
configure_file(envmapd-client.pc.in ${CMAKE_CURRENT_BINARY_DIR}/envmapd-client.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/envmapd-client.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

add_subdirectory(envmapctl)
add_subdirectory(examples)
# The Python package as it is in the tree (its modules, py.typed, _wire_schema.json), for PYTHONPATH.
install(DIRECTORY python/envmapd_client DESTINATION ${CMAKE_INSTALL_DATADIR}/envmapd/python
        FILES_MATCHING PATTERN "*.py" PATTERN "py.typed" PATTERN "_wire_schema.json" PATTERN "__pycache__" EXCLUDE)
