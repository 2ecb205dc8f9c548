# The wire format of envmapd: encoding, decoding and framing of every message, with no I/O and no
# dependencies, so that the daemon, the C++ client and the fuzzer share one implementation of SPEC.md.
file(GLOB ENVMAP_PROTOCOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(envmap_protocol STATIC ${ENVMAP_PROTOCOL_SOURCES})
add_library(envmap::protocol ALIAS envmap_protocol)
target_include_directories(envmap_protocol PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(envmap_protocol PRIVATE envmap_warnings)
# The client library is shared; it links this one in.
set_target_properties(envmap_protocol PROPERTIES POSITION_INDEPENDENT_CODE ON)

# libFuzzer exists only in clang. The fuzzer compiles the library's sources itself, so that they are
# instrumented for coverage too (linking the plain library would fuzz blind).
option(ENVMAP_BUILD_FUZZERS "Build the protocol's libFuzzer targets (clang only)" ON)
if(ENVMAP_BUILD_FUZZERS AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_executable(envmap_protocol_decode_fuzzer fuzz/decode_fuzzer.cpp ${ENVMAP_PROTOCOL_SOURCES})
  target_include_directories(envmap_protocol_decode_fuzzer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_compile_options(envmap_protocol_decode_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined -g)
  target_link_options(envmap_protocol_decode_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(envmap_protocol_decode_fuzzer PRIVATE envmap_warnings)
elseif(ENVMAP_BUILD_FUZZERS)
  message(STATUS "envmap protocol: the libFuzzer target needs clang (compiler is ${CMAKE_CXX_COMPILER_ID}); skipped")
endif()
