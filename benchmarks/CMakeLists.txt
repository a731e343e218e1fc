# Google Benchmark micro-benchmarks (see benchmarks/README.md).
find_package(benchmark REQUIRED)
