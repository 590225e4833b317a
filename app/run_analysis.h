// SPDX-License-Identifier: MIT
// Morphology of a run file, shared by `analyze` and `render --view outline`.
#pragma once

#include "io/run_file.h"
#include "morphology/analyze.h"

namespace cratersim::app {

/// The grain field a run's crater is measured on: the final field, else the bed.
/// \throws InputError naming `path` when the run holds neither.
const GrainField& crater_grains(const RunFile& run, const std::string& path);

/// Where the projectile first touched the undisturbed surface (x, z): the first trajectory
/// sample whose lowest point reaches y = 0; without a trajectory, the scene's impact point.
morphology::PlanePoint impact_point(const RunFile& run);

/// Runs the morphology pipeline on the run's grains, centred on its impact point.
morphology::CraterAnalysis analyze_run(const RunFile& run, const std::string& path,
                                       morphology::AnalysisOptions options = {});

}  // namespace cratersim::app
