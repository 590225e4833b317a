// SPDX-License-Identifier: MIT
// `cratersim check`: resolve and validate a scene, print it with its derived numbers.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "app/command.h"
#include "app/validators.h"
#include "core/capacity.h"
#include "core/log.h"
#include "core/report.h"
#include "core/scene.h"

namespace cratersim::app {

namespace {

Report sizing_report(const Scene& scene)
{
    const BedSizing z = estimate_bed_size(scene);
    Report r;
    r.add("crater_diameter_m", z.crater_diameter_m);
    r.add("penetration_m", z.penetration_m);
    r.add("travel_m", z.travel_m);
    r.add("crater_capsule_radius_m", z.crater_capsule_radius_m);
    r.add("capsule_radius_m", z.capsule_radius_m);
    r.add("wall_margin_m", z.wall_margin_m);
    r.add("floor_margin_m", z.floor_margin_m);
    r.add("diameter_m", scene.bed.diameter_m);
    r.add("height_m", scene.bed.height_m);
    r.add("impact_point_m", std::vector<double>{scene.impact.point_m[0], scene.impact.point_m[1]});
    return r;
}

/// The live region of a held far bed (run.hold_far_bed), or nothing when the whole bed is live.
std::optional<Report> live_report(const Scene& scene)
{
    const LiveRegion z = live_region(scene);
    if (!holds_far_bed(scene)) return std::nullopt;
    Report r;
    r.add("diameter_m", z.diameter_m);
    r.add("height_m", z.height_m);
    r.add("center_m", std::vector<double>{z.center_m[0], z.center_m[1]});
    r.add("holds_side", z.radial);
    r.add("holds_floor", z.floor);
    r.add("live_grains_estimate", std::round(live_grain_estimate(scene)));
    r.add("grows_with_projectile", scene.run.grow_live_region);
    return r;
}

/// Whether a fixed container holds the impact as estimated (container_fit), with what to change.
Report fit_report(const Scene& scene)
{
    const ContainerFit f = container_fit(scene);
    Report r;
    r.add("reach_m", f.reach_m);
    r.add("wall_radius_m", f.wall_radius_m);
    r.add("fits", f.fits);
    if (!f.fits) {
        r.add("centred_point_m", std::vector<double>{f.centred_point_m[0], f.centred_point_m[1]});
        r.add("centred_reach_m", f.centred_reach_m);
        r.add("suggested_bed_diameter_m", f.diameter_m);
    }
    return r;
}

struct CheckOptions {
    std::string scene_path;  // empty: the embedded default scene
    bool json = false;
};

int check(const CheckOptions& o)
{
    const Scene scene = o.scene_path.empty() ? load_default_scene() : load_scene(o.scene_path);
    const SceneDerived derived = derive(scene);
    const std::string name = o.scene_path.empty() ? "<default>" : o.scene_path;
    check_bed_fits(scene, name);
    if (const std::string w = container_fit_warning(scene, name); !w.empty()) log_warn("check: " + w);
    const bool fixed = !scene.bed.diameter_auto;  // an auto container holds the estimate by construction
    const MemoryNeed memory = bed_memory_need(scene);
    std::string sources;
    for (const auto& f : scene.sources) sources += (sources.empty() ? "" : ", ") + f;

    if (o.json) {
        Report r;
        r.add("scene_file", name);
        r.add("valid", true);
        r.add("resolved_from", sources);
        Report& d = r.child("derived");
        d = derived_report(derived);
        d.add("bed_memory_bytes", memory.bytes);
        if (scene.bed.diameter_auto || scene.bed.height_auto) r.child("sizing") = sizing_report(scene);
        if (fixed) r.child("container_fit") = fit_report(scene);
        if (auto live = live_report(scene)) r.child("live_region") = std::move(*live);
        r.child("scene") = scene_report(scene);
        std::fputs(r.to_json().c_str(), stdout);
        return 0;
    }
    std::printf("# scene %s: valid\n# resolved from: %s\n\n%s\n", name.c_str(), sources.c_str(),
                to_toml(scene).c_str());
    Report d = derived_report(derived);
    d.add("bed_memory_bytes", memory.bytes);
    std::printf("# derived\n%s", d.to_text().c_str());
    if (scene.bed.diameter_auto || scene.bed.height_auto) {
        std::printf(
            "\n# sizing (bed.%s = \"auto\")\n%s",
            scene.bed.diameter_auto ? (scene.bed.height_auto ? "diameter_m, height_m" : "diameter_m") : "height_m",
            sizing_report(scene).to_text().c_str());
        std::printf("# => container %.3f m x %.3f m deep, impact point (%.4f, %.4f) m, about %.0f grains\n",
                    scene.bed.diameter_m, scene.bed.height_m, scene.impact.point_m[0], scene.impact.point_m[1],
                    derived.expected_grain_count);
    }
    if (fixed)
        std::printf("\n# container fit (the estimated crater, bed.wall_margin_diameters included, inside the wall)\n%s",
                    fit_report(scene).to_text().c_str());
    if (auto live = live_report(scene))
        std::printf("\n# live region (run.hold_far_bed: the grains outside it start asleep and never wake)\n%s",
                    live->to_text().c_str());
    else if (far_bed_hold_needs_sleeping(scene))
        std::printf(
            "\n# live region: none (run.hold_far_bed holds the far bed asleep, so it needs "
            "run.sleeping = true: every grain is live)\n");
    return 0;
}

}  // namespace

void add_check_command(CLI::App& cli, Registry& registry)
{
    auto o = std::make_shared<CheckOptions>();
    CLI::App* sub =
        cli.add_subcommand("check",
                           "Resolve a scene against the paper's defaults, validate it, and print it with its "
                           "derived numbers (Fr, nu, Rayleigh time, dt/T_R, grain count, Uehara crater size)");
    sub->add_option("scene", o->scene_path, "Scene file (TOML); default: the embedded default scene")
        ->check(readable_file());
    sub->add_flag("--json", o->json, "Print one JSON object on stdout");
    registry.push_back({sub, [o] { return check(*o); }});
}

}  // namespace cratersim::app
