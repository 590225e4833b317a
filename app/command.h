// SPDX-License-Identifier: MIT
// How subcommands plug into the command line: each cmd_*.cpp adds its CLI11 subcommand and the
// function that runs it. The function returns the exit code (0 success, 1 failure, 2 bad input)
// or throws a cratersim exception that main() maps to one.
#pragma once

#include <functional>
#include <vector>

#include <CLI/CLI.hpp>

namespace cratersim::app {

struct Command {
    CLI::App* subcommand = nullptr;
    std::function<int()> run;
};
using Registry = std::vector<Command>;

/// `cratersim check [SCENE] [--json]` (cmd_check.cpp).
void add_check_command(CLI::App& cli, Registry& registry);

/// `cratersim info RUN.h5 [--json]` (cmd_info.cpp).
void add_info_command(CLI::App& cli, Registry& registry);

/// `cratersim render RUN.h5 [--view ...] [--size WxH] [--out FILE] [--json]` (cmd_render.cpp).
void add_render_command(CLI::App& cli, Registry& registry);

/// `cratersim analyze [RUN.h5] [--dem FILE --pixel-size M] [--json] [--out-dir DIR]` (cmd_analyze.cpp).
void add_analyze_command(CLI::App& cli, Registry& registry);

/// `cratersim compare CRATER --sweep SUMMARY [--top K] [--figure FILE]`: the simulated craters of a
/// sweep most like a given crater (cmd_compare.cpp).
void add_compare_command(CLI::App& cli, Registry& registry);

/// `cratersim morphology-report [--variants N] [--json] [--out FILE.csv]` (cmd_morphology_report.cpp).
void add_morphology_report_command(CLI::App& cli, Registry& registry);

/// `cratersim bench [--json] [--grains N] [--steps N] [--threads-list 1,2]` (cmd_bench.cpp).
void add_bench_command(CLI::App& cli, Registry& registry);

/// `cratersim bed SCENE [--json] [--cache-dir DIR] [--threads N]` (cmd_bed.cpp).
void add_bed_command(CLI::App& cli, Registry& registry);

/// `cratersim run [SCENE] [--out RUN.h5] [--json] [--resume] ...` (cmd_run.cpp): the main job.
void add_run_command(CLI::App& cli, Registry& registry);

/// `cratersim sweep SWEEP.toml [--out DIR] [--render] [--json] ...` (cmd_sweep.cpp): many impacts.
void add_sweep_command(CLI::App& cli, Registry& registry);

/// `cratersim plot SUMMARY.csv --chart NAME [--out FILE] [--json]` (cmd_plot.cpp): sweep charts.
void add_plot_command(CLI::App& cli, Registry& registry);
/// `cratersim study speed-accuracy STUDY.toml`: speed against accuracy (pipeline/study.h).
void add_study_command(CLI::App& cli, Registry& registry);

/// Runs the main job on the embedded default scene: what `cratersim` does with no subcommand.
int run_default_job();

}  // namespace cratersim::app
