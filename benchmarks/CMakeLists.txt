# Google Benchmark micro-benchmarks (see benchmarks/README.md).
find_package(benchmark REQUIRED)

# Extended-object queries: classify / arm_touch / hand_touch per configuration, rasterise per lattice.
add_executable(bench_extended bench_extended.cpp)
target_link_libraries(bench_extended PRIVATE limbwave::core benchmark::benchmark limbwave_flags)

add_executable(bench_gcm bench_gcm.cpp)
target_link_libraries(bench_gcm PRIVATE limbwave::sim benchmark::benchmark limbwave_flags)
target_compile_definitions(bench_gcm PRIVATE LIMBWAVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(bench_gcm limbwave)  # whole trials load the controller plugins

# Catch rate against observation noise (benchmarks/noise_sweep.sh draws it).
add_executable(noise_chart noise_chart.cpp)
target_link_libraries(noise_chart PRIVATE nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs limbwave_flags)

# The effort bias among DoF: a γ0 sweep on one scenario, CSV and chart (benchmarks/README.md).
add_executable(effort_bias effort_bias.cpp)
target_link_libraries(effort_bias PRIVATE limbwave::sim opencv_imgcodecs opencv_imgproc limbwave_flags)
target_compile_definitions(effort_bias PRIVATE LIMBWAVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(effort_bias limbwave)  # the closed-loop trials load the controller plugins

# Plan time against the number of objects, four controllers, CSV and chart (benchmarks/README.md).
add_executable(object_count object_count.cpp)
target_link_libraries(object_count PRIVATE limbwave::sim opencv_imgcodecs opencv_imgproc limbwave_flags)
target_compile_definitions(object_count PRIVATE LIMBWAVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(object_count limbwave)  # the oracle and field rows run trials through the plugins
