# SPDX-License-Identifier: MIT
# Benchmarks: speed is measured here (Google Benchmark), never in tests.
find_package(benchmark REQUIRED)
add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE cratersim::render benchmark::benchmark)
target_include_directories(render_bench PRIVATE "${PROJECT_SOURCE_DIR}")
