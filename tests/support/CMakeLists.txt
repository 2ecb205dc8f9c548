# The child-process spawner (test_support/child_process.h) that the suites, the benchmarks and the
# thin-client example start envmapd with. No installed program uses it, so it lives beside the
# tests' other helpers rather than in common/; it is added from the top level, outside
# ENVMAP_BUILD_TESTS, because the benchmarks and the example need it in builds without the suites.
add_library(envmap_test_support STATIC src/child_process.cpp)
add_library(envmap::test_support ALIAS envmap_test_support)
target_include_directories(envmap_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(envmap_test_support PUBLIC envmap::common PRIVATE envmap_warnings)
