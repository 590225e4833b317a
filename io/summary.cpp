// SPDX-License-Identifier: MIT
// The summary of a run file that `cratersim info` prints.
#include <algorithm>
#include <cmath>
#include <limits>

#include "io/run_file.h"

namespace cratersim::io {

namespace {

std::vector<double> column(const Eigen::Matrix3Xd& m, Eigen::Index j) { return {m(0, j), m(1, j), m(2, j)}; }

std::string joined(const std::vector<std::string>& names)
{
    std::string out;
    for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
    return out;
}

void add_metrics(Report& r, const Metrics& metrics)
{
    for (const auto& [key, value] : metrics) r.add(key, value);
}

void summarize_grains(Report& r, const GrainField& g)
{
    r.add("count", static_cast<std::int64_t>(g.size()));
    r.add("time_s", g.time_s);
    r.add("materials", joined(g.material_names));
    if (g.size() == 0) return;
    r.add("radius_min_m", g.radius_m.minCoeff());
    r.add("radius_max_m", g.radius_m.maxCoeff());
    r.add("position_min_m", std::vector<double>{g.position_m.row(0).minCoeff(), g.position_m.row(1).minCoeff(),
                                                g.position_m.row(2).minCoeff()});
    r.add("position_max_m", std::vector<double>{g.position_m.row(0).maxCoeff(), g.position_m.row(1).maxCoeff(),
                                                g.position_m.row(2).maxCoeff()});
}

void summarize_trajectory(Report& r, const Trajectory& t)
{
    r.add("samples", static_cast<std::int64_t>(t.size()));
    if (t.size() == 0) return;
    const auto last = static_cast<Eigen::Index>(t.size() - 1);
    r.add("start_time_s", t.time_s.front());
    r.add("end_time_s", t.time_s.back());
    r.add("duration_s", t.time_s.back() - t.time_s.front());
    r.add("projectile_initial_position_m", column(t.position_m, 0));
    r.add("projectile_final_position_m", column(t.position_m, last));
    const Eigen::Vector3d displacement = t.position_m.col(last) - t.position_m.col(0);
    r.add("projectile_displacement_m", std::vector<double>{displacement.x(), displacement.y(), displacement.z()});
    r.add("projectile_final_velocity_m_s", column(t.velocity_m_s, last));
    r.add("projectile_final_speed_m_s", t.velocity_m_s.col(last).norm());
}

void summarize_elevation(Report& r, const ElevationMap& e)
{
    r.add("rows", e.rows);
    r.add("cols", e.cols);
    r.add("cell_size_m", e.cell_size_m);
    r.add("extent_x_m", e.cols * e.cell_size_m);
    r.add("extent_z_m", e.rows * e.cell_size_m);
    r.add("origin_x_m", e.origin_x_m);
    r.add("origin_z_m", e.origin_z_m);
    r.add("reference_level_m", e.reference_level_m);
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    std::int64_t valid = 0;
    for (float v : e.elevation_m) {
        if (std::isnan(v)) continue;
        ++valid;
        lo = std::min(lo, v);
        hi = std::max(hi, v);
    }
    r.add("valid_cells", valid);
    r.add("no_data_cells", static_cast<std::int64_t>(e.elevation_m.size()) - valid);
    if (valid == 0) return;
    r.add("elevation_min_m", static_cast<double>(lo));
    r.add("elevation_max_m", static_cast<double>(hi));
}

void summarize_class(Report& r, const Classification& c)
{
    r.add("label", c.label);
    r.add("margin", c.margin);
    if (!c.features.empty()) add_metrics(r.child("features"), c.features);
}

}  // namespace

Report summarize(const RunFile& run)
{
    Report r;
    r.add("schema", kRunSchemaName);
    r.add("schema_version", run.schema_version);
    r.add("program_version", run.program_version);
    r.add("git_hash", run.git_hash);
    r.add("created_utc", run.created_utc);

    const Scene& s = run.scene;
    const SceneDerived d = derive(s);
    Report& scene = r.child("scene");
    scene.add("alpha_deg", s.impact.alpha_deg);
    scene.add("impact_speed_m_s", d.impact_speed_m_s);
    scene.add("froude", d.froude);
    scene.add("spin_rad_s", std::vector<double>(d.spin_rad_s.begin(), d.spin_rad_s.end()));
    scene.add("spin_sense", d.spin_sense);
    scene.add("projectile_diameter_m", s.projectile.diameter_m);
    scene.add("bed_diameter_m", s.bed.diameter_m);
    scene.add("bed_height_m", s.bed.height_m);
    scene.add("packing_fraction", s.bed.packing_fraction);
    scene.add("normal_model", to_string(s.normal_model));
    scene.add("rolling_model", to_string(s.rolling_model));
    scene.add("dt_s", s.run.dt_s);
    scene.add("seed", static_cast<std::int64_t>(s.run.seed));

    if (run.bed) summarize_grains(r.child("bed"), *run.bed);
    if (run.grains) summarize_grains(r.child("grains"), *run.grains);
    if (!run.snapshots.empty()) {
        Report& snaps = r.child("snapshots");
        snaps.add("count", static_cast<std::int64_t>(run.snapshots.size()));
        snaps.add("first_time_s", run.snapshots.front().time_s);
        snaps.add("last_time_s", run.snapshots.back().time_s);
    }
    if (run.trajectory) summarize_trajectory(r.child("trajectory"), *run.trajectory);
    if (run.elevation) summarize_elevation(r.child("elevation"), *run.elevation);
    if (!run.crater_metrics.empty() || run.crater_class) {
        Report& crater = r.child("crater");
        add_metrics(crater, run.crater_metrics);
        if (run.crater_class) summarize_class(crater.child("class"), *run.crater_class);
    }
    if (run.fate) summarize_class(r.child("fate"), *run.fate);
    if (!run.run_metrics.empty() || !run.run_notes.empty() || !run.run_series.empty()) {
        Report& notes = r.child("run");
        add_metrics(notes, run.run_metrics);
        for (const auto& [key, text] : run.run_notes) notes.add(key, text);
        for (const auto& [name, values] : run.run_series) notes.add(name, values);
    }
    return r;
}

}  // namespace cratersim::io
