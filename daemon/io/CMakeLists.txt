# envmap_io: image files and the layouts environment maps come in (six faces, crosses, strips, grids,
# equirectangular panoramas), decoded to the six cube faces of cube_face.h. Pure CPU, no GL, so the
# daemon can take uploads and the tools can load files without a context.
#
# JPEG through libjpeg-turbo (Debian's libjpeg62-turbo-dev): the well-kept decoder every distribution
# ships, with an in-memory source and RGBA output (JCS_EXT_RGBA) so no conversion pass is needed.
# PNG comes from geometry/image.h (libpng).
find_package(JPEG REQUIRED)

file(GLOB ENVMAP_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(envmap_io STATIC ${ENVMAP_IO_SOURCES})
add_library(envmap::io ALIAS envmap_io)
target_include_directories(envmap_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(envmap_io PUBLIC envmap::geometry PRIVATE JPEG::JPEG envmap_warnings)
set_target_properties(envmap_io PROPERTIES POSITION_INDEPENDENT_CODE ON)
