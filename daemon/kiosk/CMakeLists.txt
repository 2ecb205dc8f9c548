# envmap_kiosk: what a kiosk needs around the daemon. The configuration file (TOML via toml++),
# GPIO buttons and status lines (libgpiod 1.6), a camera as an environment source (libcamera), and the
# systemd notify / socket activation glue (libsystemd). Every hardware piece sits behind a small
# interface with a fake, so the daemon's tests run anywhere, and is only touched when the
# configuration names it.
#
# GPIO and camera support are auto/on/off options, like kmscube's optional features: "auto" builds
# the real backend when the library is found, "on" insists, "off" leaves a backend that says it was
# built without it (so a configured [gpio] or [camera] is a clear start-up error, never ignored).
set(ENVMAP_WITH_GPIOD auto CACHE STRING "GPIO through libgpiod 1.x: auto, on or off")
set_property(CACHE ENVMAP_WITH_GPIOD PROPERTY STRINGS auto on off)
set(ENVMAP_WITH_LIBCAMERA auto CACHE STRING "camera capture through libcamera: auto, on or off")
set_property(CACHE ENVMAP_WITH_LIBCAMERA PROPERTY STRINGS auto on off)

find_package(tomlplusplus 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ENVMAP_LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

# envmap_optional_pkg(<option> <prefix> <module spec>): sets <prefix>_USE when the option and the
# library agree that the real backend is built.
function(envmap_optional_pkg option prefix spec)
  set(${prefix}_USE OFF PARENT_SCOPE)
  string(TOLOWER "${${option}}" mode)
  if(mode STREQUAL "off")
    return()
  endif()
  pkg_check_modules(${prefix} IMPORTED_TARGET ${spec})
  if(${prefix}_FOUND)
    set(${prefix}_USE ON PARENT_SCOPE)
  elseif(mode STREQUAL "on")
    message(FATAL_ERROR "${option}=on but ${spec} was not found (Debian: see scripts/dev PACKAGES)")
  endif()
endfunction()

# libgpiod 2.x changed the whole API; the backend is written against 1.6 (Debian 12).
envmap_optional_pkg(ENVMAP_WITH_GPIOD ENVMAP_GPIOD "libgpiod>=1.6;libgpiod<2")
envmap_optional_pkg(ENVMAP_WITH_LIBCAMERA ENVMAP_LIBCAMERA "libcamera>=0.0.3")
message(STATUS "envmap kiosk: libgpiod backend ${ENVMAP_GPIOD_USE}, libcamera backend ${ENVMAP_LIBCAMERA_USE}")

file(GLOB ENVMAP_KIOSK_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM ENVMAP_KIOSK_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/src/gpio_backend_gpiod.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/gpio_backend_unavailable.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/camera_libcamera.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/camera_unavailable.cpp)
if(ENVMAP_GPIOD_USE)
  list(APPEND ENVMAP_KIOSK_SOURCES src/gpio_backend_gpiod.cpp)
else()
  list(APPEND ENVMAP_KIOSK_SOURCES src/gpio_backend_unavailable.cpp)
endif()
if(ENVMAP_LIBCAMERA_USE)
  list(APPEND ENVMAP_KIOSK_SOURCES src/camera_libcamera.cpp)
else()
  list(APPEND ENVMAP_KIOSK_SOURCES src/camera_unavailable.cpp)
endif()

add_library(envmap_kiosk STATIC ${ENVMAP_KIOSK_SOURCES})
add_library(envmap::kiosk ALIAS envmap_kiosk)
target_include_directories(envmap_kiosk PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(envmap_kiosk
  PUBLIC envmap::common envmap::geometry
  PRIVATE tomlplusplus::tomlplusplus PkgConfig::ENVMAP_LIBSYSTEMD Threads::Threads envmap_warnings)
if(ENVMAP_GPIOD_USE)
  target_link_libraries(envmap_kiosk PRIVATE PkgConfig::ENVMAP_GPIOD)
endif()
if(ENVMAP_LIBCAMERA_USE)
  target_link_libraries(envmap_kiosk PRIVATE PkgConfig::ENVMAP_LIBCAMERA)
endif()
set_target_properties(envmap_kiosk PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The configuration reader under libFuzzer (cmake/Fuzzers.cmake): the config_* sources instrumented,
# toml++ (header-only) with them; the rest of the library from the plain archive.
file(GLOB ENVMAP_CONFIG_READER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/config_*.cpp)
list(REMOVE_ITEM ENVMAP_CONFIG_READER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/config_check.cpp)
envmap_add_fuzzer(envmap_config_fuzzer SOURCES fuzz/config_fuzzer.cpp ${ENVMAP_CONFIG_READER_SOURCES}
                  LIBRARIES envmap::kiosk tomlplusplus::tomlplusplus)
