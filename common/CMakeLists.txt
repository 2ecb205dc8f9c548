# The base layer under every other module: one value-or-error type (Expected, and the daemon's Result
# and Error), one owned fd, one log, one epoll event loop, the worker pool and the cancel token. Plain
# C++20 and POSIX; it depends on nothing of the project, and everything may depend on it. Three of
# its headers are installed with the client library's, because the client's and the protocol's
# public headers include them: expected.h, mapped_region.h, render_modes.h (client/CMakeLists.txt).
file(GLOB ENVMAP_COMMON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(envmap_common STATIC ${ENVMAP_COMMON_SOURCES})
add_library(envmap::common ALIAS envmap_common)
target_include_directories(envmap_common PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(envmap_common PRIVATE Threads::Threads envmap_warnings)
# The client library is shared and links the protocol, which uses Expected.
set_target_properties(envmap_common PROPERTIES POSITION_INDEPENDENT_CODE ON)
