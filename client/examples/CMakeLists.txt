# The thin-client example: fixed-function GL on OSMesa (optional: Mesa dropped OSMesa in 25.1). It
# uses gl's CPU atlas builder for the room's atlas, which no protocol message carries.
find_package(PkgConfig REQUIRED)
pkg_check_modules(THIN_CLIENT_OSMESA IMPORTED_TARGET osmesa)
if(THIN_CLIENT_OSMESA_FOUND)
  add_executable(envmapd_thin_client thin_client.cpp fixed_function_draw.cpp)
  target_link_libraries(envmapd_thin_client PRIVATE envmapd::client envmap::gl envmap::test_support PkgConfig::THIN_CLIENT_OSMESA envmap_warnings)
else()
  message(STATUS "envmapd_thin_client: no OSMesa; the example is not built")
endif()
