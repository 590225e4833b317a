// SPDX-License-Identifier: MIT
// Reading a run file for analysis and views, shared by `analyze` and `render`.
#pragma once

#include "io/run_file.h"
#include "morphology/analyze.h"

namespace cratersim::app {

/// The run's final grain field, else its bed (what analyses and views are made of).
/// \throws InputError naming `path` when the run holds neither.
const GrainField& final_grain_field(const RunFile& run, const std::string& path);

/// Where the projectile first touched the undisturbed surface (x, z): the first trajectory
/// sample whose lowest point reaches y = 0; without a trajectory, the scene's impact point.
morphology::PlanePoint impact_point(const RunFile& run);

/// Runs the morphology pipeline on the run's grains, centred on its impact point.
morphology::CraterAnalysis analyze_run(const RunFile& run, const std::string& path,
                                       morphology::AnalysisOptions options = {});

}  // namespace cratersim::app
