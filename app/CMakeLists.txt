# SPDX-License-Identifier: MIT
# app: the `cratersim` command. Parses arguments and calls the libraries (the jobs are in
# pipeline/); no logic of its own.
add_executable(cratersim main.cpp cmd_analyze.cpp cmd_bed.cpp cmd_bench.cpp cmd_check.cpp cmd_info.cpp cmd_sweep.cpp interrupt.cpp
  cmd_morphology_report.cpp cmd_render.cpp cmd_run.cpp)
target_link_libraries(cratersim PRIVATE cratersim::pipeline cratersim::sweep_mpi
  cratersim::core cratersim::io cratersim::sim cratersim::morphology cratersim::render CLI11::CLI11)
# `cratersim plot` (sweep charts).
target_sources(cratersim PRIVATE cmd_plot.cpp cmd_study.cpp cmd_compare.cpp)
# CLI11 is header-only: each command's file compiled alone emits its inline code again (~13 s of
# each file's ~30 s under the sanitizers, 7 s at -O3). Two unity batches emit it twice, one per
# core.
set_target_properties(cratersim PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 7)
