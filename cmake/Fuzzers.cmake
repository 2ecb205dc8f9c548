# libFuzzer targets (scripts/dev fuzz, and the short fuzz step of scripts/dev test). libFuzzer exists
# only in clang, so the targets are defined only in a clang build (build-fuzz); elsewhere the option
# is a no-op.
#
# envmap_add_fuzzer(<name> SOURCES <files> [LIBRARIES <targets>]): the fuzz driver and the sources
# under test are compiled into the target itself, so that they are instrumented for coverage (linking
# the plain library would fuzz blind); LIBRARIES resolve whatever else those sources call.
option(ENVMAP_BUILD_FUZZERS "Build the libFuzzer targets (clang only)" ON)
set(ENVMAP_FUZZING OFF)
if(ENVMAP_BUILD_FUZZERS AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  set(ENVMAP_FUZZING ON)
elseif(ENVMAP_BUILD_FUZZERS)
  message(STATUS "envmap: the libFuzzer targets need clang (compiler is ${CMAKE_CXX_COMPILER_ID}); skipped")
endif()

function(envmap_add_fuzzer name)
  if(NOT ENVMAP_FUZZING)
    return()
  endif()
  cmake_parse_arguments(FUZZ "" "" "SOURCES;LIBRARIES" ${ARGN})
  add_executable(${name} ${FUZZ_SOURCES})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -g)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${FUZZ_LIBRARIES} envmap_warnings)
  set_property(GLOBAL APPEND PROPERTY ENVMAP_FUZZER_TARGETS ${name})
endfunction()
