// SPDX-License-Identifier: MIT
// `cratersim render`: off-screen PNG views of a run file (top, oblique, trajectory, snapshots).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "app/command.h"
#include "app/run_analysis.h"
#include "core/errors.h"
#include "core/format.h"
#include "core/report.h"
#include "io/run_file.h"
#include "render/views.h"

namespace cratersim::app {

namespace {

struct RenderOptions {
    std::string run_path;
    std::string view = "top";
    std::string plane = "top";
    std::string size = "1024x1024";
    std::string out;  // empty: next to the run file, RUN_<view>.png
    bool json = false;
};

// Parses "WxH"; the renderer checks the range.
std::pair<int, int> parse_size(const std::string& s)
{
    int w = 0, h = 0;
    char x = 0, extra = 0;
    if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X'))
        throw InputError("--size " + s + ": expected WIDTHxHEIGHT in pixels, e.g. 1024x768");
    return {w, h};
}

std::string default_out(const std::string& run_path, const std::string& suffix)
{
    std::filesystem::path p(run_path);
    return (p.parent_path() / (p.stem().string() + "_" + suffix + ".png")).string();
}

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

int run_render(const RenderOptions& o)
{
    const auto [w, h] = parse_size(o.size);
    render::ViewOptions vo;
    vo.width = w;
    vo.height = h;
    const RunFile run = read_run_file(o.run_path);
    Report report;
    report.add("run_file", o.run_path);
    Report& images = report.child("images");
    const auto out_for = [&](const std::string& suffix) { return o.out.empty() ? default_out(o.run_path, suffix) : o.out; };

    if (o.view == "top") {
        vo.title = "top view, elevation";
        const auto r = render::render_top_view(final_grain_field(run, o.run_path), vo);
        render::write_png(out_for("top"), r.image);
        describe(images, "top", out_for("top"), r);
    } else if (o.view == "oblique") {
        render::ObliqueOptions ob;
        ob.view = vo;
        ob.view.title = "oblique view";
        const auto r = render::render_oblique_view(final_grain_field(run, o.run_path), final_projectile(run), ob);
        render::write_png(out_for("oblique"), r.image);
        describe(images, "oblique", out_for("oblique"), r);
    } else if (o.view == "trajectory") {
        if (!run.trajectory || run.trajectory->size() == 0)
            throw InputError(o.run_path + ": holds no projectile trajectory (/trajectory): nothing to draw");
        const bool side = o.plane == "side";
        vo.title = side ? "trajectory, side view" : "trajectory, top view";
        const GrainField* background = run.grains ? &*run.grains : (run.bed ? &*run.bed : nullptr);
        const auto r = render::render_trajectory(*run.trajectory, 0.5 * run.scene.projectile.diameter_m, background,
                                                 side ? render::TrajectoryPlane::Side : render::TrajectoryPlane::Top, vo);
        const std::string suffix = side ? "trajectory_side" : "trajectory_top";
        render::write_png(out_for(suffix), r.image);
        describe(images, suffix, out_for(suffix), r);
    } else if (o.view == "outline") {
        const morphology::CraterAnalysis a = analyze_run(run, o.run_path);
        if (a.crater.status != morphology::CraterStatus::Found)
            throw InputError(o.run_path + ": no crater to outline: " + a.crater.message);
        vo.title = "crater outline";
        const auto r = render::render_outline(final_grain_field(run, o.run_path), outline_overlay(run, a), vo);
        render::write_png(out_for("outline"), r.image);
        describe(images, "outline", out_for("outline"), r);
    } else if (o.view == "snapshots") {
        if (run.snapshots.empty()) throw InputError(o.run_path + ": holds no grain snapshots (/snapshots): nothing to render");
        if (!o.out.empty()) throw InputError("--out does not apply to --view snapshots (one image per snapshot)");
        // One colour range for the whole sequence, from the final field, so frames compare.
        const auto final_view = render::render_top_view(final_grain_field(run, o.run_path), vo);
        vo.elevation_min_m = final_view.info.elevation_min_m;
        vo.elevation_max_m = final_view.info.elevation_max_m;
        for (std::size_t k = 0; k < run.snapshots.size(); ++k) {
            char suffix[32];
            std::snprintf(suffix, sizeof suffix, "snapshot_%04zu", k);
            vo.title = "t = " + format_sig(run.snapshots[k].time_s * 1e3, 4) + " ms";
            const auto r = render::render_top_view(run.snapshots[k], vo);
            render::write_png(default_out(o.run_path, suffix), r.image);
            describe(images, suffix, default_out(o.run_path, suffix), r);
        }
    }
    if (o.json) {
        std::fputs(report.to_json().c_str(), stdout);
    } else {
        for (const auto& [view, entry] : images.entries())
            if (const auto* sub = std::get_if<std::unique_ptr<Report>>(&entry))
                std::printf("%s: %s\n", view.c_str(), std::get<std::string>((*sub)->entries().front().second).c_str());
    }
    return 0;
}

}  // namespace

void add_render_command(CLI::App& cli, Registry& registry)
{
    auto o = std::make_shared<RenderOptions>();
    CLI::App* sub = cli.add_subcommand(
        "render", "Render a run file off-screen to PNG: top view coloured by elevation, oblique view with the "
                  "projectile, trajectory over the bed (top or side), crater outline with its ellipse and L_x/L_z, "
                  "or the grain snapshots as an image sequence");
    sub->add_option("run", o->run_path, "Run file (.h5)")->required();
    sub->add_option("--view", o->view, "top, oblique, trajectory, outline or snapshots")
        ->check(CLI::IsMember({"top", "oblique", "trajectory", "outline", "snapshots"}))
        ->capture_default_str();
    sub->add_option("--plane", o->plane, "For --view trajectory: top (x, z) or side (x, elevation)")
        ->check(CLI::IsMember({"top", "side"}))
        ->capture_default_str();
    sub->add_option("--size", o->size, "Image size WIDTHxHEIGHT in pixels (16 to 16384 a side)")->capture_default_str();
    sub->add_option("--out", o->out, "Output PNG (default: RUN_<view>.png beside the run file)");
    sub->add_flag("--json", o->json, "Print one JSON object on stdout");
    registry.push_back({sub, [o] { return run_render(*o); }});
}

}  // namespace cratersim::app
