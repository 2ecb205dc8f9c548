# envmap_gl: headless GL contexts (EGL surfaceless / device / GBM, OSMesa), the environment textures
# (atlas with neighbour-filled gutters, native cube map, sphere map) and the render modes.
#
# GL entry points are loaded at run time through the backend's GetProcAddress into one table
# (gl/gl_api.h) rather than by linking libGLESv2: OSMesa exports its own desktop-GL symbols, and two
# libraries exporting glClear in one process would bind every call to whichever loaded first.
find_package(PkgConfig REQUIRED)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(GBM REQUIRED IMPORTED_TARGET gbm)
# Only the GLES headers (enums, typedefs); nothing links libGLESv2.
pkg_check_modules(GLESV2 REQUIRED glesv2)

# OSMesa: removed from Mesa in 25.1, still in Debian 12. auto = use it when pkg-config finds it.
set(ENVMAP_WITH_OSMESA "auto" CACHE STRING "Build the OSMesa backend: auto, on or off")
set_property(CACHE ENVMAP_WITH_OSMESA PROPERTY STRINGS auto on off)
set(envmap_osmesa_found OFF)
if(NOT ENVMAP_WITH_OSMESA STREQUAL "off")
  pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
  if(OSMESA_FOUND)
    set(envmap_osmesa_found ON)
  elseif(ENVMAP_WITH_OSMESA STREQUAL "on")
    message(FATAL_ERROR "ENVMAP_WITH_OSMESA=on but pkg-config finds no osmesa (apt-get install libosmesa6-dev)")
  endif()
endif()
message(STATUS "envmap_gl: OSMesa backend ${envmap_osmesa_found}")

file(GLOB ENVMAP_GL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# Exactly one of the two OSMesa files is built: the real backend or the one that says it is absent.
if(envmap_osmesa_found)
  list(REMOVE_ITEM ENVMAP_GL_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/backend_osmesa_absent.cpp)
else()
  list(REMOVE_ITEM ENVMAP_GL_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/backend_osmesa.cpp)
endif()

add_library(envmap_gl STATIC ${ENVMAP_GL_SOURCES})
add_library(envmap::gl ALIAS envmap_gl)
target_include_directories(envmap_gl PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  ${GLESV2_INCLUDE_DIRS}
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(envmap_gl
  PUBLIC envmap::geometry envmap::io
  PRIVATE PkgConfig::EGL PkgConfig::GBM ${CMAKE_DL_LIBS} envmap_warnings)
if(envmap_osmesa_found)
  target_link_libraries(envmap_gl PRIVATE PkgConfig::OSMESA)
  target_compile_definitions(envmap_gl PUBLIC ENVMAP_HAVE_OSMESA=1)
else()
  target_compile_definitions(envmap_gl PUBLIC ENVMAP_HAVE_OSMESA=0)
endif()
# Our own prototypes come from the loaded table; the header's would invite direct calls.
target_compile_definitions(envmap_gl PUBLIC GL_GLES_PROTOTYPES=0)
set_target_properties(envmap_gl PROPERTIES POSITION_INDEPENDENT_CODE ON)
