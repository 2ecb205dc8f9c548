# Google Benchmark programs. Medians over repeated runs on a noisy machine:
#   ./build/bench/uv_generation_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
add_executable(uv_generation_bench uv_generation_bench.cpp)
target_link_libraries(uv_generation_bench PRIVATE envmap::geometry benchmark::benchmark envmap_warnings)
