cmake_minimum_required(VERSION 3.25)
project(envmapd VERSION 0.4.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# A compiler cache when one is installed (Debian's ccache): rebuilds of unchanged translation units
# cost a hash. The cache lives outside the tree (ccache's default, ~/.cache/ccache, or CCACHE_DIR),
# so a fresh clone on the same machine reuses it. ENVMAP_CCACHE=OFF builds without it.
option(ENVMAP_CCACHE "Compile through ccache when it is installed" ON)
if(ENVMAP_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(ENVMAP_CCACHE_PROGRAM ccache)
  if(ENVMAP_CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER "${ENVMAP_CCACHE_PROGRAM}")
    set(CMAKE_C_COMPILER_LAUNCHER "${ENVMAP_CCACHE_PROGRAM}")
  endif()
endif()

option(ENVMAP_WERROR "Treat compiler warnings as errors (CI builds)" OFF)
option(ENVMAP_BUILD_TESTS "Build the GoogleTest suites" ON)
option(ENVMAP_BUILD_BENCH "Build the Google Benchmark programs" ON)

# One warning set for every target of the project.
add_library(envmap_warnings INTERFACE)
target_compile_options(envmap_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Wunused
  -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion -Wformat=2
  $<$<BOOL:${ENVMAP_WERROR}>:-Werror>)

# The release every program reports (--version, hello_reply): ENVMAPD_VERSION, from project() above.
add_library(envmap_version INTERFACE)
target_compile_definitions(envmap_version INTERFACE ENVMAPD_VERSION="${PROJECT_VERSION}")

find_package(glm REQUIRED)
find_package(PNG REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(hwy REQUIRED)
include(cmake/Fuzzers.cmake)

add_subdirectory(common)
add_subdirectory(tests/support)  # the child-process spawner of the tests, benchmarks and example
add_subdirectory(daemon)
add_subdirectory(protocol)
add_subdirectory(client)

if(ENVMAP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(ENVMAP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
include(cmake/Packaging.cmake)
