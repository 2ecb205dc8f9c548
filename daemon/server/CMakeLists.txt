# envmap_server: the daemon's event loop, transport (listeners, connections, fd passing, memfd),
# render scheduling, UV cache and protocol sessions; envmapd is its main().
file(GLOB ENVMAP_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM ENVMAP_SERVER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/main.cpp)
add_library(envmap_server STATIC ${ENVMAP_SERVER_SOURCES})
add_library(envmap::server ALIAS envmap_server)
target_include_directories(envmap_server PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(envmap_server PUBLIC envmap::common envmap::protocol envmap::gl envmap::geometry envmap::kiosk PRIVATE envmap_version envmap_warnings)

add_executable(envmapd src/main.cpp)
target_link_libraries(envmapd PRIVATE envmap::server CLI11::CLI11 envmap_version envmap_warnings)
install(TARGETS envmapd RUNTIME DESTINATION bin)
