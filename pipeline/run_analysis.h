// SPDX-License-Identifier: MIT
// Reading a run file for analysis and views, shared by `analyze` and `render`.
#pragma once

#include <array>
#include <optional>

#include "io/run_file.h"
#include "morphology/analyze.h"
#include "morphology/fate.h"

namespace cratersim::pipeline {

/// The run's final grain field, else its bed (what analyses and views are made of).
/// \throws InputError naming `path` when the run holds neither.
const GrainField& final_grain_field(const io::RunFile& run, const std::string& path);

/// Where the projectile first touched the undisturbed surface (x, z): the first trajectory
/// sample whose lowest point reaches y = 0; without a trajectory, the scene's impact point.
morphology::PlanePoint impact_point(const io::RunFile& run);

/// Horizontal window {x_min, x_max, z_min, z_max} (m) of the grains' extent (centres +- r)
/// clipped to the container and a margin (10 % of its radius plus two grain diameters), or
/// nothing when no grain lies outside that: a grain thrown far away must not stretch the map or
/// the view (and, stretched enough, make it too large to compute).
std::optional<std::array<double, 4>> clipped_window(const io::RunFile& run, const GrainField& grains);

/// Runs the morphology pipeline on the run's grains, centred on its impact point.
morphology::CraterAnalysis analyze_run(const io::RunFile& run, const std::string& path,
                                       morphology::AnalysisOptions options = {});

/// The projectile's fate by the rules of this build (morphology/README.md, "Projectile fate") from
/// the run's trajectory and why its projectile stopped (the run note `end_reason`); nothing when the
/// run file holds no trajectory. A run file written under earlier rules gets today's fate.
std::optional<morphology::FateDecision> run_fate(const io::RunFile& run);

}  // namespace cratersim::pipeline
