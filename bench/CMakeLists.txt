# Google Benchmark programs. Medians over repeated runs on a noisy machine:
#   ./build/bench/uv_generation_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
add_executable(uv_generation_bench uv_generation_bench.cpp)
target_link_libraries(uv_generation_bench PRIVATE envmap::geometry benchmark::benchmark envmap_warnings)
#   ./build/bench/memfd_seal_bench     (sealing a frame's memfd: the unmapping that huge pages shorten)
add_executable(memfd_seal_bench memfd_seal_bench.cpp)
target_link_libraries(memfd_seal_bench PRIVATE envmap::server benchmark::benchmark envmap_warnings)

# envmap-bench: run time against error for every mode, in-process and through envmapd (bench/README.md).
#   ./build/bench/envmap-bench --quick      (about a minute)     --full   (docs/benchmarks.md's figures)
add_executable(envmap-bench envmap_bench.cpp bench_grid.cpp bench_csv.cpp bench_measure.cpp bench_report.cpp bench_preset_report.cpp bench_provenance.cpp bench_readback.cpp bench_refresh.cpp bench_skips.cpp
  daemon_client.cpp)
target_link_libraries(envmap-bench PRIVATE envmap::gl envmap::geometry envmap::protocol envmapd::client envmap::test_support CLI11::CLI11
                      envmap_warnings)
target_compile_definitions(envmap-bench PRIVATE
  ENVMAPD_BINARY="$<TARGET_FILE:envmapd>"
  ENVMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ENVMAP_BENCH_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot_pareto.py")
add_dependencies(envmap-bench envmapd)
