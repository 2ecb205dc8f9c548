# One GoogleTest executable per test source file, so ctest runs them in parallel and a crash in one
# suite does not hide the others. Files named *stress_test.cpp carry the ctest label "stress": the
# default suite runs them on a small sample, `scripts/dev stress` on the full one (README).
set(envmap_sanitized_gcc OFF)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*address")
  set(envmap_sanitized_gcc ON)
endif()

function(envmap_add_test_dir dir)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  foreach(src IN LISTS sources)
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    # envmap::test_support: the child-process spawner that the suites start envmapd with (tests/support).
    target_link_libraries(${name} PRIVATE ${ARGN} envmap::test_support GTest::gtest GTest::gtest_main envmap_version
                          envmap_warnings)
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
    # The source root as CMake knows it, for tests that read the tree's files (SPEC.md, the example
    # configuration, debian/): __FILE__ is not reliable for that (ccache's base_dir makes it relative).
    target_compile_definitions(${name} PRIVATE ENVMAP_TEST_OUTPUT_DIR="${CMAKE_BINARY_DIR}/test-output"
                               ENVMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    # GCC 12 with -fsanitize=address at -O1 and above reports -Wmaybe-uninitialized inside libstdc++'s
    # own headers when std::regex is used (the std::function in its NFA state): the instrumentation,
    # not the code, makes the flow look uninitialised. A suite that includes <regex> keeps it a warning
    # in a sanitizer build (the ci preset), in the log, rather than an error.
    if(envmap_sanitized_gcc)
      file(STRINGS ${src} regex_include REGEX "^#include <regex>")
      if(regex_include)
        target_compile_options(${name} PRIVATE -Wno-error=maybe-uninitialized)
      endif()
    endif()
    set(labels unit)
    if(name MATCHES "stress")
      set(labels stress)
    endif()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 1800 LABELS ${labels})
  endforeach()
endfunction()

envmap_add_test_dir(common envmap::common)
envmap_add_test_dir(support)
envmap_add_test_dir(geometry envmap::geometry)
# uv_simd_test runs the SIMD pass on each Highway target in turn (hwy::SetSupportedTargetsForTest).
target_link_libraries(uv_simd_test PRIVATE hwy::hwy)
envmap_add_test_dir(io envmap::io)
# hdr_image_test writes an OpenEXR file with channels of its own (a depth-only image).
# (PkgConfig::OPENEXR is global: daemon/io found it.)
target_link_libraries(hdr_image_test PRIVATE PkgConfig::OPENEXR)
envmap_add_test_dir(server envmap::server)
# The envmapd suites start the daemon themselves.
foreach(suite envmapd_test envmapd_kiosk_test envmapd_resources_test envmapd_atlas_test envmapd_quality_test
              kiosk_config_flags_test)
  target_compile_definitions(${suite} PRIVATE ENVMAPD_BINARY="$<TARGET_FILE:envmapd>")
  add_dependencies(${suite} envmapd)
endforeach()
# The fallback suite runs the daemon and envmapctl against it.
target_compile_definitions(envmapd_backend_fallback_test PRIVATE ENVMAPD_BINARY="$<TARGET_FILE:envmapd>"
                           ENVMAPCTL_BINARY="$<TARGET_FILE:envmapctl>")
add_dependencies(envmapd_backend_fallback_test envmapd envmapctl)
envmap_add_test_dir(gl envmap::gl)
envmap_add_test_dir(tools envmap::render_command envmap::gl)
# The envmap-render suite runs the tool itself.
target_compile_definitions(envmap_render_test PRIVATE ENVMAP_RENDER_BINARY="$<TARGET_FILE:envmap-render>")
add_dependencies(envmap_render_test envmap-render)
# ... and envmap-sky, for an HDR environment to render.
target_compile_definitions(envmap_render_test PRIVATE ENVMAP_SKY_BINARY="$<TARGET_FILE:envmap-sky>")
add_dependencies(envmap_render_test envmap-sky)
envmap_add_test_dir(protocol envmap::protocol)
envmap_add_test_dir(kiosk envmap::kiosk)
envmap_add_test_dir(client envmapd::client envmap::gl envmap::io envmap::common)
# Each pytest entry is one ctest entry that passes however many of its tests skipped, so each writes
# its own JUnit file here (--junitxml), and scripts/check_skips.py reads them with ctest's: a skip
# inside pytest is policed like a GoogleTest one (skip_policing checks that every pytest entry does).
set(ENVMAP_PYTEST_JUNIT_DIR ${CMAKE_BINARY_DIR}/test-output/pytest)
include(client/client_tests.cmake)
# The hostile-client suite (tests/hostile, pytest; Python3 found by client_tests.cmake): run alone, it
# measures a good client's latency and the daemon's memory while the attacks run.
if(Python3_FOUND)
  add_test(NAME hostile_pytest COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider -rs
           --junitxml=${ENVMAP_PYTEST_JUNIT_DIR}/hostile_pytest.xml ${CMAKE_CURRENT_SOURCE_DIR}/hostile)
  # It bounds the daemon's RSS during and after each attack, so under AddressSanitizer (the ci preset)
  # the daemon runs without ASan's quarantine of freed blocks and returns freed memory at once: with
  # the defaults, the 256 MiB quarantine alone would hold more than the bounds allow. Use-after-free
  # detection stays on in every other suite. (ASAN_OPTIONS means nothing to an unsanitised build.)
  set(hostile_asan_options "detect_leaks=1 quarantine_size_mb=0 thread_local_quarantine_size_kb=0 allocator_release_to_os_interval_ms=0")
  set_tests_properties(hostile_pytest PROPERTIES LABELS hostile TIMEOUT 600 RUN_SERIAL TRUE
                       ENVIRONMENT "ENVMAPD_BINARY=$<TARGET_FILE:envmapd>;ASAN_OPTIONS=${hostile_asan_options}")
endif()
# The dependency rule of README.md and docs/DESIGN.md §3, on the sources' includes.
if(Python3_FOUND)
  add_test(NAME dependency_rule COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/ci/dependency_rule_test.py)
  set_tests_properties(dependency_rule PROPERTIES LABELS unit)
  # The mirror the system and cross tests debootstrap from, read from sample apt sources.
  add_test(NAME debian_mirror COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/ci/debian_mirror_test.py)
  set_tests_properties(debian_mirror PROPERTIES LABELS unit)
endif()
# The skip policing itself (tests/ci/skip_policing_test.py): a daemon that cannot start makes the
# pytest suites fail under ENVMAP_CI=1 and their skips fail scripts/check_skips.py otherwise; the
# tsan-threads step's GoogleTest XML is read alike; every pytest entry of this tree writes its JUnit file.
if(Python3_FOUND)
  add_test(NAME skip_policing COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/ci/skip_policing_test.py
           ${CMAKE_BINARY_DIR} ${ENVMAP_PYTEST_JUNIT_DIR})
  set_tests_properties(skip_policing PROPERTIES LABELS unit TIMEOUT 300)
endif()
# The browser thin client in headless Chromium through websockify (tests/browser; exit 77: skipped
# when chromium, websockify or GL is missing).
if(Python3_FOUND)
  add_test(NAME browser_thin_client COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/browser_test.py)
  set_tests_properties(browser_thin_client PROPERTIES LABELS browser TIMEOUT 300 SKIP_RETURN_CODE 77
                       ENVIRONMENT "ENVMAPD_BINARY=$<TARGET_FILE:envmapd>")
endif()
# The thin-client benchmark (bench/thin_client_bench.py) at its smallest, so that it keeps working.
if(Python3_FOUND)
  add_test(NAME bench_thin_client_smoke COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/thin_client_bench.py
           --reps 1 --poses 2 --csv ${CMAKE_BINARY_DIR}/test-output/thin_client.csv)
  set_tests_properties(bench_thin_client_smoke PROPERTIES LABELS unit TIMEOUT 300
                       ENVIRONMENT "ENVMAPD_BINARY=$<TARGET_FILE:envmapd>")
endif()
if(ENVMAP_BUILD_BENCH)  # envmap-bench --smoke and its CSV (bench/README.md)
  envmap_add_test_dir(bench)
  target_compile_definitions(envmap_bench_test PRIVATE ENVMAP_BENCH_BINARY="$<TARGET_FILE:envmap-bench>")
  add_dependencies(envmap_bench_test envmap-bench)
endif()
# The installed client library through pkg-config and find_package, from a DESTDIR install of this
# build tree (tests/packaging/install_consumer_test.sh).
# A consumer is compiled with this build's CMAKE_CXX_FLAGS (in CI, the sanitizers': a library built
# with them links only into a program built with them).
add_test(NAME install_consumer COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/packaging/install_consumer_test.sh
         ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install_consumer PROPERTIES LABELS unit TIMEOUT 300 ENVIRONMENT "CXXFLAGS=${CMAKE_CXX_FLAGS}")
