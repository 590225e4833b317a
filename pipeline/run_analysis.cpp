// SPDX-License-Identifier: MIT
// Morphology of a run file: which grains, which impact point.
#include "pipeline/run_analysis.h"

#include <algorithm>

#include "core/errors.h"

namespace cratersim::pipeline {

const GrainField& final_grain_field(const io::RunFile& run, const std::string& path)
{
    if (run.grains) return *run.grains;
    if (run.bed) return *run.bed;
    throw InputError(path + ": holds no grain field (neither /grains nor /bed)");
}

morphology::PlanePoint impact_point(const io::RunFile& run)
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

std::optional<std::array<double, 4>> clipped_window(const io::RunFile& run, const GrainField& g)
{
    const double radius = 0.5 * run.scene.bed.diameter_m;
    if (g.size() == 0 || !(radius > 0.0)) return std::nullopt;
    const auto& p = g.position_m;
    const auto& r = g.radius_m;
    std::array<double, 4> e{(p.row(0).transpose() - r).minCoeff(), (p.row(0).transpose() + r).maxCoeff(),
                            (p.row(2).transpose() - r).minCoeff(), (p.row(2).transpose() + r).maxCoeff()};
    const double limit = 1.1 * radius + 4.0 * r.maxCoeff();
    if (e[0] >= -limit && e[1] <= limit && e[2] >= -limit && e[3] <= limit) return std::nullopt;
    e = {std::max(e[0], -limit), std::min(e[1], limit), std::max(e[2], -limit), std::min(e[3], limit)};
    if (!(e[1] > e[0]) || !(e[3] > e[2])) return std::nullopt;  // every grain outside: leave it to the callers
    return e;
}

morphology::CraterAnalysis analyze_run(const io::RunFile& run, const std::string& path,
                                       morphology::AnalysisOptions options)
{
    const morphology::PlanePoint p = impact_point(run);
    if (!options.crater.impact_point) options.crater.impact_point = p;
    if (!options.reference.centre) options.reference.centre = p;
    if (options.crater.grain_diameter_m <= 0.0) options.crater.grain_diameter_m = run.scene.grains.mean_diameter_m();
    const GrainField& grains = final_grain_field(run, path);
    // The cell in diameters of the grains as they are (their mean, as the rasteriser's own default
    // d/4 takes it), not of the scene's nominal distribution: the default stays that very cell.
    if (options.raster.cell_size_m <= 0.0 && grains.size() > 0)
        options.raster.cell_size_m = run.scene.output.map_cell_diameters * morphology::mean_grain_diameter(grains);
    if (const auto w = clipped_window(run, grains); w && !options.raster.x_min_m) {
        options.raster.x_min_m = (*w)[0];
        options.raster.x_max_m = (*w)[1];
        options.raster.z_min_m = (*w)[2];
        options.raster.z_max_m = (*w)[3];
    }
    try {
        return morphology::analyze(grains, options);
    } catch (const InputError& e) {
        throw InputError(path + ": " + e.what());
    }
}

std::optional<morphology::FateDecision> run_fate(const io::RunFile& run)
{
    if (!run.trajectory || run.trajectory->size() == 0) return std::nullopt;
    std::string ended_by = io::run_note(run, "end_reason");
    if (!morphology::is_fate_end(ended_by)) ended_by.clear();  // one classify_fate does not read: not recorded
    return morphology::classify_fate(*run.trajectory, 0.5 * run.scene.projectile.diameter_m, ended_by);
}

}  // namespace cratersim::pipeline
