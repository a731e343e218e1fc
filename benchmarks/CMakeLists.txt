# Google Benchmark micro-benchmarks (see benchmarks/README.md).
find_package(benchmark REQUIRED)

# Extended-object queries: classify / arm_touch / hand_touch per configuration, rasterise per lattice.
add_executable(bench_extended bench_extended.cpp)
target_link_libraries(bench_extended PRIVATE limbwave::core benchmark::benchmark limbwave_flags)
