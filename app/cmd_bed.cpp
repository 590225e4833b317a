// SPDX-License-Identifier: MIT
// `cratersim bed SCENE`: prepare the scene's granular bed (or reuse the cached one) and report
// its packing fraction, profile, surface and grain count.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include "app/command.h"
#include "app/validators.h"
#include "core/format.h"
#include "core/log.h"
#include "core/report.h"
#include "core/scene.h"
#include "pipeline/bed_cache.h"

namespace cratersim::app {

namespace {

struct BedOptions {
    std::string scene_path;
    bool json = false;
    std::string cache_dir;  // empty: default_bed_cache_dir()
    int threads = -1;  // < 0: the scene's run.threads
};

/// Peak resident memory of this process, in bytes (Linux VmHWM; 0 elsewhere).
double peak_rss_bytes()
{
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) * 1024.0;
    return 0.0;
}

std::string seconds(double s) { return s < 0.0 ? std::string("?") : format_number(std::round(s)) + " s"; }

int bed(const BedOptions& o)
{
    Scene scene = load_scene(o.scene_path);
    if (o.threads >= 0) scene.run.threads = o.threads;
    const std::string dir = o.cache_dir.empty() ? pipeline::default_bed_cache_dir() : o.cache_dir;
    const auto t0 = std::chrono::steady_clock::now();
    auto last = t0 - std::chrono::hours(1);
    std::string last_phase;
    const auto progress = [&](const sim::BedProgress& p) {
        const auto now = std::chrono::steady_clock::now();
        if (p.phase == last_phase && now - last < std::chrono::seconds(2)) return;
        last = now;
        last_phase = p.phase;
        char b[256];
        std::snprintf(b, sizeof b, "bed: %-16s t = %.3f s  KE = %.3g J/grain  settled %zu/%zu  left %s",
                      p.phase.c_str(), p.time_s, p.kinetic_energy_per_grain_j, p.grains_settled, p.grains,
                      seconds(p.eta_s).c_str());
        log_info(b);
    };
    const pipeline::CachedBed c = pipeline::prepare_or_load_bed(scene, dir, progress);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const sim::BedMeasurement& m = c.measurement;
    const double d = scene.grains.mean_diameter_m();
    if (!c.settled) log_warn("bed: a settling stage hit its time cap before the kinetic-energy criterion");

    Report r;
    r.add("scene_file", o.scene_path);
    r.add("bed_file", c.path);
    r.add("cached", c.cached);
    r.add("key_hash", c.key_hash);
    r.add("phi", m.phi);
    r.add("packing_fraction_target", scene.bed.packing_fraction);
    r.add("settling_friction", c.protocol.settling_friction);
    r.add("friction_from_calibration", c.protocol.friction_from_calibration);
    r.add("grain_count", static_cast<std::int64_t>(c.bed.size()));
    r.add("inserted_grains", static_cast<std::int64_t>(c.inserted_grains));
    r.add("method", to_string(c.protocol.method));
    if (c.protocol.method == BedMethod::Tiled)
        r.add("tiled_relax", to_string(c.protocol.relax_interior_wakes ? TiledRelax::Whole : TiledRelax::Band));
    r.add("settled", c.settled);
    r.add("simulated_time_s", c.simulated_time_s);
    r.add("dt_s", c.protocol.dt_s);
    r.add("kinetic_energy_per_grain_j", m.kinetic_energy_per_grain_j);
    r.add("settle_kinetic_energy_j", scene.bed.settle_kinetic_energy_j);
    r.add("max_overlap_over_diameter", m.max_overlap_over_diameter);
    r.add("outside_container", static_cast<std::int64_t>(m.outside_container));
    r.add("surface_mean_y_m", m.surface.mean_y_m);
    r.add("surface_std_m", m.surface.std_m);
    r.add("surface_std_over_diameter", m.surface.std_m / d);
    r.add("column_surface_std_m", c.column_surface_std_m);
    Report& probe = r.child("probe");
    probe.add("radius_m", m.probe.radius_m);
    probe.add("y_min_m", m.probe.y_min_m);
    probe.add("y_max_m", m.probe.y_max_m);
    std::vector<double> depth, phi;
    for (const auto& s : m.profile) {
        depth.push_back(0.5 * (s.y_min_m + s.y_max_m));
        phi.push_back(s.phi);
    }
    Report& profile = r.child("phi_profile");
    profile.add("depth_m", depth);
    profile.add("phi", phi);
    r.add("solver_bytes_per_grain", c.solver_bytes_per_grain);
    r.add("peak_rss_bytes", peak_rss_bytes());
    r.add("preparation_wall_s", c.preparation_wall_s);
    r.add("wall_s", wall);
    std::fputs((o.json ? r.to_json() : r.to_text()).c_str(), stdout);
    return 0;
}

}  // namespace

void add_bed_command(CLI::App& cli, Registry& registry)
{
    auto o = std::make_shared<BedOptions>();
    CLI::App* sub = cli.add_subcommand(
        "bed",
        "Prepare the scene's granular bed (paper, section II: random insertion, settling under a "
        "calibrated friction, flat cut, relaxation) or reuse the cached one; report phi and the grain count");
    sub->add_option("scene", o->scene_path, "Scene file (TOML)")->required()->check(readable_file());
    sub->add_flag("--json", o->json, "Print one JSON object on stdout");
    sub->add_option("--cache-dir", o->cache_dir,
                    "Bed cache folder (default: $CRATERSIM_BED_CACHE, else $XDG_CACHE_HOME/cratersim/beds, "
                    "else ~/.cache/cratersim/beds)");
    sub->add_option("--threads", o->threads, "OpenMP threads (0: all); the bed does not depend on it")
        ->check(CLI::Range(0, 1024));
    registry.push_back({sub, [o] { return bed(*o); }});
}

}  // namespace cratersim::app
