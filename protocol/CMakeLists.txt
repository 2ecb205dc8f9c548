# The wire format of envmapd: encoding, decoding and framing of every message, with no I/O and no
# dependencies, so that the daemon, the C++ client and the fuzzer share one implementation of SPEC.md.
file(GLOB ENVMAP_PROTOCOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(envmap_protocol STATIC ${ENVMAP_PROTOCOL_SOURCES})
add_library(envmap::protocol ALIAS envmap_protocol)
target_include_directories(envmap_protocol PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
# Its errors are common's Expected (header only: nothing of common's code is linked).
target_link_libraries(envmap_protocol PUBLIC envmap::common PRIVATE envmap_warnings)
# The client library is shared; it links this one in.
set_target_properties(envmap_protocol PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The framer and decoder under libFuzzer (cmake/Fuzzers.cmake).
envmap_add_fuzzer(envmap_protocol_decode_fuzzer SOURCES fuzz/decode_fuzzer.cpp ${ENVMAP_PROTOCOL_SOURCES})
if(TARGET envmap_protocol_decode_fuzzer)
  target_include_directories(envmap_protocol_decode_fuzzer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include
    ${PROJECT_SOURCE_DIR}/common/include)
endif()
