// SPDX-License-Identifier: MIT
// The standard views of a run file.
#include "app/run_views.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "app/run_analysis.h"
#include "core/errors.h"
#include "core/format.h"

namespace cratersim::app {

namespace {

std::optional<render::SphereShape> final_projectile(const RunFile& run)
{
    if (!run.trajectory || run.trajectory->size() == 0) return std::nullopt;
    const auto last = static_cast<Eigen::Index>(run.trajectory->size() - 1);
    const auto p = run.trajectory->position_m.col(last);
    return render::SphereShape{{p.x(), p.y(), p.z()}, 0.5 * run.scene.projectile.diameter_m};
}

void describe(Report& images, const std::string& view, const std::string& path, const render::Rendered& r)
{
    Report& e = images.child(view);
    e.add("path", path);
    e.add("width_px", r.image.width);
    e.add("height_px", r.image.height);
    e.add("grains_drawn", static_cast<std::int64_t>(r.info.grains_drawn));
    e.add("grains_total", static_cast<std::int64_t>(r.info.grains_total));
    e.add("elevation_min_m", r.info.elevation_min_m);
    e.add("elevation_max_m", r.info.elevation_max_m);
    e.add("render_s", r.info.render_s);
}

// The crater's outline, equivalent ellipse and L_x / L_z arrows (drawn just outside the outline,
// as in the paper's figure 2b), with the class and main metrics in the legend.
render::CraterOverlay outline_overlay(const RunFile& run, const morphology::CraterAnalysis& a)
{
    const morphology::CraterMetrics& m = a.crater.metrics;
    render::CraterOverlay ov;
    double x0 = HUGE_VAL, x1 = -HUGE_VAL, z0 = HUGE_VAL, z1 = -HUGE_VAL;
    for (const auto& p : a.crater.outline) {
        ov.outline_m.push_back({p.x_m, p.z_m});
        x0 = std::min(x0, p.x_m), x1 = std::max(x1, p.x_m), z0 = std::min(z0, p.z_m), z1 = std::max(z1, p.z_m);
    }
    ov.ellipse_center_m = std::array<double, 2>{m.centroid_x_m, m.centroid_z_m};
    ov.ellipse_semi_major_m = m.semi_major_m;
    ov.ellipse_semi_minor_m = m.semi_minor_m;
    ov.ellipse_orientation_rad = m.orientation_rad;
    const double gap = 0.08 * std::max(x1 - x0, z1 - z0);
    ov.l_x_m = std::array<std::array<double, 2>, 2>{{{x0, z0 - gap}, {x1, z0 - gap}}};
    const double zc = 0.5 * (z0 + z1);
    ov.l_z_m = std::array<std::array<double, 2>, 2>{{{x1 + gap, zc - 0.5 * m.l_z_m}, {x1 + gap, zc + 0.5 * m.l_z_m}}};
    ov.legend.push_back("class: " + a.classification().label + " (margin " + format_sig(a.shape.margin, 2) + ")");
    ov.legend.push_back("Lx/Lz = " + format_sig(m.aspect_ratio, 3) + ", D_eq = " + format_sig(m.d_eq_m * 1e3, 3) + " mm");
    ov.legend.push_back("max depth = " + format_sig(m.max_depth_m * 1e3, 3) + " mm");
    if (run.fate) ov.legend.push_back("fate: " + run.fate->label);
    return ov;
}

}  // namespace

std::string default_view_path(const std::string& run_path, const std::string& suffix)
{
    std::filesystem::path p(run_path);
    return (p.parent_path() / (p.stem().string() + "_" + suffix + ".png")).string();
}

void render_view(const RunFile& run, const std::string& run_path, const std::string& view, const std::string& plane,
                 render::ViewOptions vo, const std::string& out, Report& images)
{
    const auto out_for = [&](const std::string& suffix) { return out.empty() ? default_view_path(run_path, suffix) : out; };
    if (view == "top") {
        vo.title = "top view, elevation";
        const auto r = render::render_top_view(final_grain_field(run, run_path), vo);
        render::write_png(out_for("top"), r.image);
        describe(images, "top", out_for("top"), r);
    } else if (view == "oblique") {
        render::ObliqueOptions ob;
        ob.view = vo;
        ob.view.title = "oblique view";
        const auto r = render::render_oblique_view(final_grain_field(run, run_path), final_projectile(run), ob);
        render::write_png(out_for("oblique"), r.image);
        describe(images, "oblique", out_for("oblique"), r);
    } else if (view == "trajectory") {
        if (!run.trajectory || run.trajectory->size() == 0)
            throw InputError(run_path + ": holds no projectile trajectory (/trajectory): nothing to draw");
        const bool side = plane == "side";
        vo.title = side ? "trajectory, side view" : "trajectory, top view";
        const GrainField* background = run.grains ? &*run.grains : (run.bed ? &*run.bed : nullptr);
        const auto r = render::render_trajectory(*run.trajectory, 0.5 * run.scene.projectile.diameter_m, background,
                                                 side ? render::TrajectoryPlane::Side : render::TrajectoryPlane::Top, vo);
        const std::string suffix = side ? "trajectory_side" : "trajectory_top";
        render::write_png(out_for(suffix), r.image);
        describe(images, suffix, out_for(suffix), r);
    } else if (view == "outline") {
        const morphology::CraterAnalysis a = analyze_run(run, run_path);
        if (a.crater.status != morphology::CraterStatus::Found)
            throw InputError(run_path + ": no crater to outline: " + a.crater.message);
        vo.title = "crater outline";
        const auto r = render::render_outline(final_grain_field(run, run_path), outline_overlay(run, a), vo);
        render::write_png(out_for("outline"), r.image);
        describe(images, "outline", out_for("outline"), r);
    } else if (view == "snapshots") {
        if (run.snapshots.empty()) throw InputError(run_path + ": holds no grain snapshots (/snapshots): nothing to render");
        if (!out.empty()) throw InputError("--out does not apply to --view snapshots (one image per snapshot)");
        // One colour range for the whole sequence, from the final field, so frames compare.
        const auto final_view = render::render_top_view(final_grain_field(run, run_path), vo);
        vo.elevation_min_m = final_view.info.elevation_min_m;
        vo.elevation_max_m = final_view.info.elevation_max_m;
        for (std::size_t k = 0; k < run.snapshots.size(); ++k) {
            char suffix[32];
            std::snprintf(suffix, sizeof suffix, "snapshot_%04zu", k);
            vo.title = "t = " + format_sig(run.snapshots[k].time_s * 1e3, 4) + " ms";
            const auto r = render::render_top_view(run.snapshots[k], vo);
            render::write_png(default_view_path(run_path, suffix), r.image);
            describe(images, suffix, default_view_path(run_path, suffix), r);
        }
    }
}

}  // namespace cratersim::app
