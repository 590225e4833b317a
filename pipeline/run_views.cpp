// SPDX-License-Identifier: MIT
// The standard views of a run file.
#include "pipeline/run_views.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "core/errors.h"
#include "core/format.h"
#include "core/output_file.h"
#include "pipeline/run_analysis.h"

namespace cratersim::pipeline {

namespace {

std::optional<render::SphereShape> final_projectile(const io::RunFile& run)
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
    // Surface beyond the colour range (grains in flight or on the wall), drawn in marker colours.
    e.add("pixels_above_colour_range", static_cast<std::int64_t>(r.info.pixels_above_range));
    e.add("pixels_below_colour_range", static_cast<std::int64_t>(r.info.pixels_below_range));
    e.add("render_s", r.info.render_s);
}

// The crater's outline, equivalent ellipse and L_x / L_z arrows (drawn just outside the outline,
// as in the paper's figure 2b), with the class and main metrics in the legend.
render::CraterOverlay outline_overlay(const io::RunFile& run, const morphology::CraterAnalysis& a,
                                      const std::array<double, 4>& region)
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
    // Below and right of the crater, or above and left where that side leaves the view.
    const double inset = 0.02 * std::max(region[1] - region[0], region[3] - region[2]);
    const double zx = z0 - gap >= region[2] + inset ? z0 - gap : std::min(z1 + gap, region[3] - inset);
    ov.l_x_m = std::array<std::array<double, 2>, 2>{{{x0, zx}, {x1, zx}}};
    const double zc = 0.5 * (z0 + z1);
    const double xz = x1 + gap <= region[1] - inset ? x1 + gap : std::max(x0 - gap, region[0] + inset);
    ov.l_z_m = std::array<std::array<double, 2>, 2>{{{xz, zc - 0.5 * m.l_z_m}, {xz, zc + 0.5 * m.l_z_m}}};
    ov.legend.push_back("class: " + a.classification().label + " (margin " + format_sig(a.shape.margin, 2) + ")");
    // D_eq at the grain scale (the one to set beside the paper's and crater laws), the raw
    // outline's beside it (morphology/README.md "Metrics").
    ov.legend.push_back("Lx/Lz = " + format_sig(m.aspect_ratio, 3) +
                        ", D_eq = " + format_sig(m.d_eq_smooth_m * 1e3, 3) + " mm (raw outline " +
                        format_sig(m.d_eq_m * 1e3, 3) + " mm)");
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

void check_view_outputs(const std::string& run_path, const std::string& view, const std::string& plane,
                        const std::string& out)
{
    if (!out.empty()) {
        if (view == "snapshots") throw InputError("--out does not apply to --view snapshots (one image per snapshot)");
        check_output_file(out, "--out");
        std::string ext = std::filesystem::path(out).extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
        if (ext != ".png")
            throw InputError("--out " + out + ": images are written as PNG only: give a name ending in .png");
        return;
    }
    const std::string suffix = view == "trajectory"  ? (plane == "side" ? "trajectory_side" : "trajectory_top")
                               : view == "snapshots" ? "snapshot_0000"
                                                     : view;
    check_output_file(default_view_path(run_path, suffix), "");
}

namespace {

// The region of a view of `grains`: the renderer's own (their extent) unless grains lie far
// outside the container, then the container's (stragglers drawn where they fall inside it).
std::optional<std::array<double, 4>> view_region(const io::RunFile& run, const GrainField& grains)
{
    auto w = clipped_window(run, grains);
    if (!w) return std::nullopt;
    const double pad = 0.02 * std::max((*w)[1] - (*w)[0], (*w)[3] - (*w)[2]);
    return std::array<double, 4>{(*w)[0] - pad, (*w)[1] + pad, (*w)[2] - pad, (*w)[3] + pad};
}

const GrainField& drawable_field(const io::RunFile& run, const std::string& run_path)
{
    const GrainField& g = final_grain_field(run, run_path);
    if (g.size() == 0)
        throw InputError(run_path + ": its " + (run.grains ? "final grain field (/grains)" : "bed (/bed)") +
                         " holds no grains: nothing to draw");
    return g;
}

}  // namespace

void render_view(const io::RunFile& run, const std::string& run_path, const std::string& view, const std::string& plane,
                 render::ViewOptions vo, const std::string& out, Report& images)
{
    check_view_outputs(run_path, view, plane, out);
    const auto out_for = [&](const std::string& suffix) {
        return out.empty() ? default_view_path(run_path, suffix) : out;
    };
    if ((view == "top" || view == "oblique" || view == "outline" || view == "snapshots") && !vo.region_m)
        vo.region_m = view_region(run, drawable_field(run, run_path));
    if (view == "top") {
        vo.title = "top view, elevation";
        const auto r = render::render_top_view(drawable_field(run, run_path), vo);
        render::write_png(out_for("top"), r.image);
        describe(images, "top", out_for("top"), r);
    } else if (view == "oblique") {
        render::ObliqueOptions ob;
        ob.view = vo;
        ob.view.title = "oblique view";
        const auto r = render::render_oblique_view(drawable_field(run, run_path), final_projectile(run), ob);
        render::write_png(out_for("oblique"), r.image);
        describe(images, "oblique", out_for("oblique"), r);
    } else if (view == "trajectory") {
        if (!run.trajectory || run.trajectory->size() == 0)
            throw InputError(run_path + ": holds no projectile trajectory (/trajectory): nothing to draw");
        const bool side = plane == "side";
        vo.title = side ? "trajectory, side view" : "trajectory, top view";
        const GrainField* background = run.grains ? &*run.grains : (run.bed ? &*run.bed : nullptr);
        const auto r =
            render::render_trajectory(*run.trajectory, 0.5 * run.scene.projectile.diameter_m, background,
                                      side ? render::TrajectoryPlane::Side : render::TrajectoryPlane::Top, vo);
        const std::string suffix = side ? "trajectory_side" : "trajectory_top";
        render::write_png(out_for(suffix), r.image);
        describe(images, suffix, out_for(suffix), r);
    } else if (view == "outline") {
        const morphology::CraterAnalysis a = analyze_run(run, run_path);
        if (a.crater.status != morphology::CraterStatus::Found)
            throw InputError(run_path + ": no crater to outline: " + a.crater.message);
        vo.title = "crater outline";
        const GrainField& g = drawable_field(run, run_path);
        std::array<double, 4> region{HUGE_VAL, -HUGE_VAL, HUGE_VAL, -HUGE_VAL};
        if (vo.region_m) {
            region = *vo.region_m;
        } else {
            for (Eigen::Index i = 0; i < g.position_m.cols(); ++i) {
                const double x = g.position_m(0, i), z = g.position_m(2, i), r = g.radius_m[i];
                region = {std::min(region[0], x - r), std::max(region[1], x + r), std::min(region[2], z - r),
                          std::max(region[3], z + r)};
            }
        }
        const auto r = render::render_outline(g, outline_overlay(run, a, region), vo);
        render::write_png(out_for("outline"), r.image);
        describe(images, "outline", out_for("outline"), r);
    } else if (view == "snapshots") {
        if (run.snapshots.empty())
            throw InputError(run_path + ": holds no grain snapshots (/snapshots): nothing to render");
        // One colour range for the whole sequence, from the final field, so frames compare.
        const auto final_view = render::render_top_view(drawable_field(run, run_path), vo);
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

}  // namespace cratersim::pipeline
