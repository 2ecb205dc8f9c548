# The geometry core: pure CPU, no GL. Meshes, reflections, cube faces, clipping, atlas UVs, the
# ray-traced reference and the error metrics.
file(GLOB ENVMAP_GEOMETRY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(envmap_geometry STATIC ${ENVMAP_GEOMETRY_SOURCES})
add_library(envmap::geometry ALIAS envmap_geometry)
target_include_directories(envmap_geometry PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(envmap_geometry PUBLIC glm::glm envmap::common PRIVATE PNG::PNG Threads::Threads hwy::hwy envmap_warnings)
# src/ for Highway's dynamic dispatch, which includes uv_lookup_kernel.cpp once per SIMD target.
target_include_directories(envmap_geometry PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# No fused multiply-add contraction: the SIMD per-vertex pass must give the scalar path's bits, and
# GCC would fuse a*b+c differently in each (on x86 targets with FMA, and in the scalar code on ARM).
target_compile_options(envmap_geometry PRIVATE -ffp-contract=off)
# GLM's experimental extensions (gtx) are used for a few helpers.
target_compile_definitions(envmap_geometry PUBLIC GLM_ENABLE_EXPERIMENTAL)
set_target_properties(envmap_geometry PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The OBJ loader under libFuzzer (cmake/Fuzzers.cmake): uploaded meshes are untrusted text.
envmap_add_fuzzer(envmap_obj_fuzzer SOURCES fuzz/obj_fuzzer.cpp src/obj_loader.cpp src/mesh.cpp LIBRARIES envmap::geometry)
