# SPDX-License-Identifier: MIT
# app: the `cratersim` command. Parses arguments and calls the libraries; no logic of its own.
# Cached prepared beds (sim + io composed): a library so that tests and later commands use it.
add_library(cratersim_bed_cache STATIC bed_cache.cpp)
add_library(cratersim::bed_cache ALIAS cratersim_bed_cache)
target_include_directories(cratersim_bed_cache PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(cratersim_bed_cache PUBLIC cratersim::core cratersim::io cratersim::sim PRIVATE cratersim::flags)

add_executable(cratersim main.cpp cmd_analyze.cpp cmd_bed.cpp cmd_bench.cpp cmd_check.cpp cmd_info.cpp
  cmd_morphology_report.cpp cmd_render.cpp cmd_run.cpp run_analysis.cpp run_views.cpp)
target_link_libraries(cratersim PRIVATE cratersim::bed_cache
  cratersim::core cratersim::io cratersim::sim cratersim::morphology cratersim::render CLI11::CLI11)
