// SPDX-License-Identifier: MIT
// Cached prepared beds: key, lookup, preparation, atomic save through the run file.
#include "pipeline/bed_cache.h"

#include <chrono>
#include <cstdlib>
#include <filesystem>

#include "core/capacity.h"
#include "core/errors.h"
#include "core/log.h"
#include "io/run_file.h"
#include "sim/contact_model.h"

namespace cratersim::pipeline {

namespace {

namespace fs = std::filesystem;

constexpr const char* kKeyNote = "bed_key";
constexpr const char* kHashNote = "bed_key_hash";

sim::Particles particles_of(const GrainField& bed, const Scene& scene)
{
    const std::vector<double> density(bed.material_names.size(), scene.grain_material().density_kg_m3);
    const std::vector<sim::TypeId> type(bed.material_names.size(), sim::kGrainType);
    return sim::from_grain_field(bed, density, type);
}

}  // namespace

std::string default_bed_cache_dir()
{
    if (const char* e = std::getenv("CRATERSIM_BED_CACHE"); e && *e) return e;
    if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return (fs::path(x) / "cratersim" / "beds").string();
    if (const char* h = std::getenv("HOME"); h && *h) return (fs::path(h) / ".cache" / "cratersim" / "beds").string();
    return "cratersim-beds";
}

std::string bed_cache_file(const Scene& scene, const std::string& cache_dir)
{
    const sim::BedProtocol protocol = sim::resolve_bed_protocol(
        scene, scene.bed.settling_friction ? sim::PackingCalibration{} : sim::load_packing_calibration());
    return (fs::path(cache_dir) / ("bed-" + sim::bed_key_hash(sim::bed_key_text(scene, protocol)) + ".h5")).string();
}

CachedBed prepare_or_load_bed(const Scene& scene, const std::string& cache_dir,
                              const sim::BedProgressCallback& progress)
{
    CachedBed out;
    out.protocol = sim::resolve_bed_protocol(
        scene, scene.bed.settling_friction ? sim::PackingCalibration{} : sim::load_packing_calibration());
    out.key_text = sim::bed_key_text(scene, out.protocol);
    out.key_hash = sim::bed_key_hash(out.key_text);
    out.path = (fs::path(cache_dir) / ("bed-" + out.key_hash + ".h5")).string();

    if (fs::exists(out.path)) {
        try {
            io::RunFile f = io::read_run_file(out.path);
            if (f.bed && f.bed_contacts && io::run_note(f, kKeyNote) == out.key_text) {
                out.bed = std::move(*f.bed);
                out.contacts = std::move(*f.bed_contacts);
                out.cached = true;
                out.inserted_grains = static_cast<std::size_t>(metric(f.run_metrics, "inserted_grains", 0.0));
                out.simulated_time_s = metric(f.run_metrics, "simulated_time_s", 0.0);
                out.settled = metric(f.run_metrics, "settled", 0.0) != 0.0;
                out.solver_bytes_per_grain = metric(f.run_metrics, "solver_bytes_per_grain", 0.0);
                out.preparation_wall_s = metric(f.run_metrics, "preparation_wall_s", 0.0);
                out.column_surface_std_m = metric(f.run_metrics, "column_surface_std_m", 0.0);
                out.measurement = sim::measure_bed(particles_of(out.bed, scene), scene, out.protocol);
                return out;
            }
            log_warn("bed cache: " + out.path +
                     (f.bed && io::run_note(f, kKeyNote) == out.key_text
                          ? " holds no contacts (written by an older cratersim); preparing it again"
                          : " holds another bed (key collision); preparing it again"));
        } catch (const InputError& e) {
            log_warn("bed cache: " + out.path + " unreadable (" + e.what() + "); preparing it again");
        }
    }

    // A bed that cannot fit in memory is refused before anything is created.
    check_bed_fits(scene, scene.sources.empty() ? std::string("<scene>") : scene.sources.back());
    // The folder first: a preparation takes minutes, and its result must have somewhere to go.
    std::error_code ec;
    fs::create_directories(cache_dir, ec);
    if (ec || !fs::is_directory(cache_dir))
        throw IoError("bed cache: cannot create the folder " + cache_dir + ": " +
                      (ec ? ec.message() : std::string("a file of that name exists")) +
                      " (set --cache-dir or $CRATERSIM_BED_CACHE)");
    const auto t0 = std::chrono::steady_clock::now();
    sim::PreparedBed p = sim::prepare_bed(scene, out.protocol, progress);
    out.preparation_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out.inserted_grains = p.inserted_grains;
    out.simulated_time_s = p.simulated_time_s;
    out.settled = p.settled;
    out.solver_bytes_per_grain = static_cast<double>(p.solver_memory_bytes) / static_cast<double>(p.inserted_grains);
    out.measurement = p.measurement;
    out.column_surface_std_m = p.column_surface.std_m;
    const std::vector<std::string> names{scene.grain_material().name, scene.projectile_material().name,
                                         scene.wall_material().name};
    out.bed = sim::to_grain_field(p.grains, names, p.simulated_time_s);
    out.contacts = std::move(p.contacts);

    io::RunFile f;
    f.scene = scene;
    f.bed = out.bed;
    f.bed_contacts = out.contacts;
    f.run_notes = {{kKeyNote, out.key_text}, {kHashNote, out.key_hash}, {"bed_method", to_string(out.protocol.method)}};
    f.run_metrics = {{"phi", out.measurement.phi},
                     {"settling_friction", out.protocol.settling_friction},
                     {"inserted_grains", static_cast<double>(out.inserted_grains)},
                     {"simulated_time_s", out.simulated_time_s},
                     {"settled", out.settled ? 1.0 : 0.0},
                     {"solver_bytes_per_grain", out.solver_bytes_per_grain},
                     {"preparation_wall_s", out.preparation_wall_s},
                     {"column_surface_std_m", out.column_surface_std_m}};
    if (out.protocol.method == BedMethod::Tiled) {
        f.run_metrics.emplace_back("tile_width_m", out.protocol.tile_width_m);
        f.run_metrics.emplace_back("image_rebuilds", static_cast<double>(p.image_rebuilds));
        f.run_metrics.emplace_back("wall_rattlers", static_cast<double>(p.wall_rattlers));
    }
    io::write_run_file(out.path, f);
    return out;
}

}  // namespace cratersim::pipeline
