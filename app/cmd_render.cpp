// SPDX-License-Identifier: MIT
// `cratersim render`: off-screen PNG views of a run file (top, oblique, trajectory, snapshots).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "app/command.h"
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

const GrainField& final_grains(const RunFile& run, const std::string& path)
{
    if (run.grains) return *run.grains;
    if (run.bed) return *run.bed;
    throw InputError(path + ": holds no grain field (neither /grains nor /bed): nothing to render");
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
        const auto r = render::render_top_view(final_grains(run, o.run_path), vo);
        render::write_png(out_for("top"), r.image);
        describe(images, "top", out_for("top"), r);
    } else if (o.view == "oblique") {
        render::ObliqueOptions ob;
        ob.view = vo;
        ob.view.title = "oblique view";
        const auto r = render::render_oblique_view(final_grains(run, o.run_path), final_projectile(run), ob);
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
    } else if (o.view == "snapshots") {
        if (run.snapshots.empty()) throw InputError(o.run_path + ": holds no grain snapshots (/snapshots): nothing to render");
        if (!o.out.empty()) throw InputError("--out does not apply to --view snapshots (one image per snapshot)");
        // One colour range for the whole sequence, from the final field, so frames compare.
        const auto final_view = render::render_top_view(final_grains(run, o.run_path), vo);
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
                  "projectile, trajectory over the bed (top or side), or the grain snapshots as an image sequence");
    sub->add_option("run", o->run_path, "Run file (.h5)")->required();
    sub->add_option("--view", o->view, "top, oblique, trajectory or snapshots")
        ->check(CLI::IsMember({"top", "oblique", "trajectory", "snapshots"}))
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
