# envmap_io: image files and the layouts environment maps come in (six faces, crosses, strips, grids,
# equirectangular panoramas), decoded to the six cube faces of cube_face.h. Pure CPU, no GL, so the
# daemon can take uploads and the tools can load files without a context.
#
# JPEG through libjpeg-turbo (Debian's libjpeg62-turbo-dev): the well-kept decoder every distribution
# ships, with an in-memory source and RGBA output (JCS_EXT_RGBA) so no conversion pass is needed.
# PNG comes from geometry/image.h (libpng).
# Radiance HDR through stb_image (libstb-dev: Debian builds stb once, as libstb.so, with pkg-config
# "stb"; the headers are included without STB_IMAGE_IMPLEMENTATION). OpenEXR through OpenEXR 3.1
# (libopenexr-dev, pkg-config "OpenEXR": its CMake package drags in Imath's Python targets, whose
# files Debian ships in another package). Both for HDR environments: io/hdr_image.h says why these.
find_package(JPEG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
pkg_check_modules(OPENEXR REQUIRED IMPORTED_TARGET GLOBAL OpenEXR>=3.1)

file(GLOB ENVMAP_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(envmap_io STATIC ${ENVMAP_IO_SOURCES})
add_library(envmap::io ALIAS envmap_io)
target_include_directories(envmap_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(envmap_io PUBLIC envmap::geometry PRIVATE JPEG::JPEG PkgConfig::STB PkgConfig::OPENEXR envmap_warnings)
set_target_properties(envmap_io PROPERTIES POSITION_INDEPENDENT_CODE ON)
