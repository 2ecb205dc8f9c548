# The client suites' extras (included from tests/CMakeLists.txt after envmap_add_test_dir(client)):
# where the daemon and envmapctl are, the C++ encoder dump for the Python tests, the pytest run and
# the thin-client comparison.
foreach(t client_daemon_test client_resume_test envmapctl_test)
  target_compile_definitions(${t} PRIVATE ENVMAPD_BINARY="$<TARGET_FILE:envmapd>")
  add_dependencies(${t} envmapd)
endforeach()
target_compile_definitions(envmapctl_test PRIVATE ENVMAPCTL_BINARY="$<TARGET_FILE:envmapctl>")
add_dependencies(envmapctl_test envmapctl)

add_executable(envmap_protocol_dump ${CMAKE_CURRENT_SOURCE_DIR}/client/protocol_dump.cpp)
target_link_libraries(envmap_protocol_dump PRIVATE envmap::protocol envmap_warnings)

find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND)
  # --junitxml: the skips inside this one ctest entry, for scripts/check_skips.py (ENVMAP_PYTEST_JUNIT_DIR,
  # tests/CMakeLists.txt).
  add_test(NAME client_python_pytest
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -rs -p no:cacheprovider
            --junitxml=${ENVMAP_PYTEST_JUNIT_DIR}/client_python_pytest.xml ${PROJECT_SOURCE_DIR}/client/python/tests)
  # TIMEOUT: 44 s alone under ASan on the 2-core machine, past 120 s beside the browser suite; the
  # bound is generous so that only a hang fails it.
  set_tests_properties(client_python_pytest PROPERTIES
    LABELS unit TIMEOUT 400
    ENVIRONMENT "ENVMAPD_BINARY=$<TARGET_FILE:envmapd>;ENVMAP_PROTOCOL_DUMP=$<TARGET_FILE:envmap_protocol_dump>;ENVMAP_PROTOCOL_SPEC=${PROJECT_SOURCE_DIR}/protocol/SPEC.md")
endif()

if(TARGET envmapd_thin_client)
  # 77: no daemon or no GL here; the example says why. It compares with the daemon's frame at the
  # daemon's default quality (the same refinement and projection as its default get_uvs) at one
  # sample per pixel, as the thin client draws. Measured (daemon on EGL surfaceless llvmpipe, the thin
  # client on OSMesa, Mesa 22.3.6): 89.32 dB, max abs error 1 over 4384 mirror pixels at the balanced
  # preset's refinement and box projection; 81.54 dB at the fast preset's.
  add_test(NAME client_thin_client_matches_atlas_proj
    COMMAND envmapd_thin_client --spawn $<TARGET_FILE:envmapd> --min-psnr 75 --max-abs 2)
  set_tests_properties(client_thin_client_matches_atlas_proj PROPERTIES LABELS unit TIMEOUT 120 SKIP_RETURN_CODE 77)
endif()
