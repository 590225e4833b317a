// SPDX-License-Identifier: MIT
// Morphology of a run file: which grains, which impact point.
#include "app/run_analysis.h"

#include "core/errors.h"

namespace cratersim::app {

const GrainField& final_grain_field(const RunFile& run, const std::string& path)
{
    if (run.grains) return *run.grains;
    if (run.bed) return *run.bed;
    throw InputError(path + ": holds no grain field (neither /grains nor /bed)");
}

morphology::PlanePoint impact_point(const RunFile& run)
{
    if (run.trajectory) {
        const std::size_t k = run.trajectory->first_contact(0.5 * run.scene.projectile.diameter_m);
        if (k < run.trajectory->size()) {
            const auto p = run.trajectory->position_m.col(static_cast<Eigen::Index>(k));
            return {p.x(), p.z()};
        }
    }
    return {run.scene.impact.point_m[0], run.scene.impact.point_m[1]};
}

morphology::CraterAnalysis analyze_run(const RunFile& run, const std::string& path, morphology::AnalysisOptions options)
{
    const morphology::PlanePoint p = impact_point(run);
    if (!options.crater.impact_point) options.crater.impact_point = p;
    if (!options.reference.centre) options.reference.centre = p;
    if (options.crater.grain_diameter_m <= 0.0) options.crater.grain_diameter_m = run.scene.grains.mean_diameter_m();
    return morphology::analyze(final_grain_field(run, path), options);
}

}  // namespace cratersim::app
