// SPDX-License-Identifier: MIT
// `cratersim render`: off-screen PNG views of a run file (top, oblique, trajectory, snapshots).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>

#include "app/command.h"
#include "core/errors.h"
#include "core/format.h"
#include "core/report.h"
#include "io/run_file.h"
#include "pipeline/run_views.h"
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

// Parses "WxH" and checks the range, before anything is read or drawn.
std::pair<int, int> parse_size(const std::string& s)
{
    const std::string usage = "--size " + s + ": expected WIDTHxHEIGHT in pixels, e.g. 1024x768";
    const std::size_t x = s.find_first_of("xX");
    if (x == std::string::npos) throw InputError(usage);
    long long side[2] = {0, 0};
    const std::string parts[2] = {s.substr(0, x), s.substr(x + 1)};
    for (int i = 0; i < 2; ++i) {
        const std::string& t = parts[i];
        const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), side[i]);
        if (t.empty() || end != t.data() + t.size() || (ec != std::errc() && ec != std::errc::result_out_of_range))
            throw InputError(usage);
        if (ec == std::errc::result_out_of_range) side[i] = std::numeric_limits<long long>::max();
    }
    for (long long v : side)
        if (v < render::kMinImageSide || v > render::kMaxImageSide)
            throw InputError("--size " + s + ": image size is not supported: allowed " +
                             std::to_string(render::kMinImageSide) + " to " + std::to_string(render::kMaxImageSide) +
                             " pixels a side");
    return {static_cast<int>(side[0]), static_cast<int>(side[1])};
}

int run_render(const RenderOptions& o)
{
    const auto [w, h] = parse_size(o.size);
    render::ViewOptions vo;
    vo.width = w;
    vo.height = h;
    pipeline::check_view_outputs(o.run_path, o.view, o.plane, o.out);
    const io::RunFile run = io::read_run_file(o.run_path);
    Report report;
    report.add("run_file", o.run_path);
    Report& images = report.child("images");
    pipeline::render_view(run, o.run_path, o.view, o.plane, vo, o.out, images);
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
        "render",
        "Render a run file off-screen to PNG: top view coloured by elevation, oblique view with the "
        "projectile, trajectory over the bed (top or side), crater outline with its ellipse and L_x/L_z, "
        "or the grain snapshots as an image sequence");
    sub->add_option("run", o->run_path, "Run file (.h5)")->required();
    sub->add_option("--view", o->view, "top, oblique, trajectory, outline or snapshots")
        ->check(CLI::IsMember({"top", "oblique", "trajectory", "outline", "snapshots"}))
        ->capture_default_str();
    sub->add_option("--plane", o->plane, "For --view trajectory: top (x, z) or side (x, elevation)")
        ->check(CLI::IsMember({"top", "side"}))
        ->capture_default_str();
    sub->add_option("--size", o->size, "Image size WIDTHxHEIGHT in pixels (16 to 8192 a side)")->capture_default_str();
    sub->add_option("--out", o->out, "Output PNG, a name ending in .png (default: RUN_<view>.png beside the run file)");
    sub->add_flag("--json", o->json, "Print one JSON object on stdout");
    registry.push_back({sub, [o] { return run_render(*o); }});
}

}  // namespace cratersim::app
