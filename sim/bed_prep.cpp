// SPDX-License-Identifier: MIT
// Bed preparation: calibration table, overlap-free grid insertion, the settling protocol, the
// cache key's inputs and the bed's measurements.
#include "sim/bed_prep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <numeric>
#include <sstream>

#include "core/embedded.h"
#include "core/errors.h"
#include "core/material.h"
#include "sim/bed.h"
#include "sim/impact.h"
#include "sim/solver.h"

namespace cratersim::sim {

namespace {

std::string num(double v)
{
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
}

std::vector<std::string> split(const std::string& line, char sep)
{
    std::vector<std::string> out;
    std::stringstream in(line);
    std::string item;
    while (std::getline(in, item, sep)) {
        const auto a = item.find_first_not_of(" \t\r");
        const auto b = item.find_last_not_of(" \t\r");
        out.push_back(a == std::string::npos ? std::string() : item.substr(a, b - a + 1));
    }
    return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Calibration

PackingCalibration parse_packing_calibration(std::string_view csv, const std::string& name)
{
    PackingCalibration t;
    t.source = name;
    std::stringstream in{std::string(csv)};
    std::string line;
    int line_no = 0, col_mu = -1, col_phi = -1;
    bool header = false;
    while (std::getline(in, line)) {
        ++line_no;
        const auto first = line.find_first_not_of(" \t\r");
        if (first == std::string::npos || line[first] == '#') continue;
        const std::vector<std::string> cells = split(line, ',');
        const std::string where = name + ":" + std::to_string(line_no) + ": ";
        if (!header) {
            for (std::size_t c = 0; c < cells.size(); ++c) {
                if (cells[c] == "settling_friction") col_mu = static_cast<int>(c);
                if (cells[c] == "phi") col_phi = static_cast<int>(c);
            }
            if (col_mu < 0 || col_phi < 0) throw InputError(where + "header must name settling_friction and phi");
            header = true;
            continue;
        }
        const auto at = [&](int c) {
            if (c >= static_cast<int>(cells.size())) throw InputError(where + "too few columns");
            char* end = nullptr;
            const double v = std::strtod(cells[static_cast<std::size_t>(c)].c_str(), &end);
            if (cells[static_cast<std::size_t>(c)].empty() || *end != '\0' || !std::isfinite(v))
                throw InputError(where + "'" + cells[static_cast<std::size_t>(c)] + "' is not a number");
            return v;
        };
        t.friction.push_back(at(col_mu));
        t.phi.push_back(at(col_phi));
    }
    if (t.friction.size() < 2) throw InputError(name + ": a calibration table needs at least two rows");
    return t;
}

PackingCalibration load_packing_calibration()
{
    const EmbeddedFile* f = find_embedded(kPackingCalibrationPath);
    if (!f)
        throw InputError("no packing calibration table embedded (datasets/" + std::string(kPackingCalibrationPath) +
                         "); set bed.settling_friction in the scene");
    return parse_packing_calibration(f->text, "datasets/" + std::string(kPackingCalibrationPath));
}

double settling_friction_for(const PackingCalibration& t, double phi)
{
    std::vector<std::size_t> order(t.phi.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return t.phi[a] < t.phi[b]; });
    for (std::size_t k = 1; k < order.size(); ++k)
        if (!(t.friction[order[k]] < t.friction[order[k - 1]]) || !(t.phi[order[k]] > t.phi[order[k - 1]]))
            throw InputError(t.source + ": phi must decrease strictly as the settling friction grows");
    const double lo = t.phi[order.front()], hi = t.phi[order.back()];
    if (!(phi >= lo - kCalibrationSlack && phi <= hi + kCalibrationSlack))
        throw InputError("bed.packing_fraction = " + num(phi) + ": outside the calibrated range [" + num(lo) + ", " +
                         num(hi) + "] of " + t.source + " (+- " + num(kCalibrationSlack) +
                         "); set bed.settling_friction instead");
    if (phi <= lo) return t.friction[order.front()];
    if (phi >= hi) return t.friction[order.back()];
    for (std::size_t k = 1; k < order.size(); ++k) {
        const std::size_t a = order[k - 1], b = order[k];
        if (phi <= t.phi[b]) {
            const double w = (phi - t.phi[a]) / (t.phi[b] - t.phi[a]);
            return t.friction[a] + w * (t.friction[b] - t.friction[a]);
        }
    }
    return t.friction[order.back()];
}

// ---------------------------------------------------------------------------------------------
// Insertion

std::vector<std::size_t> exact_counts(const std::vector<double>& w, std::size_t n)
{
    const double total = std::accumulate(w.begin(), w.end(), 0.0);
    std::vector<std::size_t> c(w.size());
    std::vector<std::pair<double, std::size_t>> rem;
    std::size_t used = 0;
    for (std::size_t k = 0; k < w.size(); ++k) {
        const double e = static_cast<double>(n) * w[k] / total;
        c[k] = static_cast<std::size_t>(std::floor(e));
        used += c[k];
        rem.push_back({e - std::floor(e), k});
    }
    std::stable_sort(rem.begin(), rem.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (std::size_t k = 0; used < n && k < rem.size(); ++k, ++used) ++c[rem[k].second];
    return c;
}

std::vector<Sphere> grid_insertion(const InsertionSpec& spec)
{
    if (spec.diameters_m.empty() || spec.diameters_m.size() != spec.number_weights.size())
        throw InputError("insertion: diameters and weights must be non-empty and of equal length");
    const double d_max = *std::max_element(spec.diameters_m.begin(), spec.diameters_m.end());
    const double s = spec.cell_factor * d_max;
    // Cells of the disc whose square lies wholly inside the cylinder (or every cell of the square
    // box), in a fixed order.
    std::vector<std::pair<double, double>> cells;
    if (spec.square_half_width_m > 0.0) {
        const double a = spec.square_half_width_m;
        const auto m = static_cast<int>(std::llround(2.0 * a / s));
        if (std::abs(m * s - 2.0 * a) > 1e-9 * a)
            throw InputError("insertion: the square box is not a whole number of cells of " + num(s) + " m");
        for (int iz = 0; iz < m; ++iz)
            for (int ix = 0; ix < m; ++ix) cells.push_back({-a + (ix + 0.5) * s, -a + (iz + 0.5) * s});
    } else {
        const int half = static_cast<int>(std::ceil(spec.container_radius_m / s)) + 1;
        for (int iz = -half; iz <= half; ++iz)
            for (int ix = -half; ix <= half; ++ix) {
                const double x = ix * s, z = iz * s;
                if (std::hypot(std::abs(x) + 0.5 * s, std::abs(z) + 0.5 * s) <= spec.container_radius_m)
                    cells.push_back({x, z});
            }
    }
    if (cells.empty() && spec.grain_count > 0) throw InputError("insertion: container too small for one grain cell");

    SplitMix64 rng(spec.seed);
    const std::vector<std::size_t> counts = exact_counts(spec.number_weights, spec.grain_count);
    std::vector<double> diameters;
    diameters.reserve(spec.grain_count);
    for (std::size_t k = 0; k < counts.size(); ++k) diameters.insert(diameters.end(), counts[k], spec.diameters_m[k]);
    for (std::size_t i = diameters.size(); i > 1; --i) {  // Fisher-Yates
        const auto j = static_cast<std::size_t>(rng.next() % i);
        std::swap(diameters[i - 1], diameters[j]);
    }
    std::vector<Sphere> out(spec.grain_count);
    for (std::size_t i = 0; i < spec.grain_count; ++i) {
        const std::size_t layer = i / cells.size();
        const auto [cx, cz] = cells[i % cells.size()];
        const double cy = spec.floor_y_m - 0.5 * s - static_cast<double>(layer) * s;
        const double free = 0.5 * (s - diameters[i]);  // centre range that keeps the grain in its cell
        Sphere& g = out[i];
        const double jx = free * (2.0 * rng.uniform() - 1.0), jy = free * (2.0 * rng.uniform() - 1.0),
                     jz = free * (2.0 * rng.uniform() - 1.0);
        g.position_m = Eigen::Vector3d(cx + jx, cy + jy, cz + jz);
        const double vx = 2.0 * rng.uniform() - 1.0, vy = 2.0 * rng.uniform() - 1.0, vz = 2.0 * rng.uniform() - 1.0;
        g.velocity_m_s = spec.initial_speed_m_s * Eigen::Vector3d(vx, vy, vz);
        g.radius_m = 0.5 * diameters[i];
        g.density_kg_m3 = spec.density_kg_m3;
        g.type = spec.type;
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// Protocol, key

BedProtocol resolve_bed_protocol(const Scene& scene, const PackingCalibration& table)
{
    BedProtocol p;
    if (scene.bed.settling_friction) {
        p.settling_friction = *scene.bed.settling_friction;
    } else {
        p.settling_friction = settling_friction_for(table, scene.bed.packing_fraction);
        p.friction_from_calibration = true;
    }
    const double tr = rayleigh_time(scene.grain_material(), 0.5 * scene.grains.min_diameter_m());
    p.dt_s = std::max(scene.run.dt_s, 0.15 * tr);
    const double R = 0.5 * scene.bed.diameter_m;
    const double h = 1.05 * scene.bed.height_m + 4.0 * scene.grains.max_diameter_m();
    p.inserted_grains = static_cast<std::size_t>(
        std::ceil((scene.bed.packing_fraction + 0.005) * std::numbers::pi * R * R * h / scene.grains.mean_volume_m3()));
    // Tiled: a periodic block of whole insertion cells (at least 8 a side), its own grain count.
    const double cell = p.insertion_cell_factor * scene.grains.max_diameter_m();
    const double tile = std::max(8.0, std::round(scene.bed.tile_width_m / cell)) * cell;
    p.method = scene.bed.method != BedMethod::Auto
                   ? scene.bed.method
                   : (scene.bed.diameter_m >= 3.0 * tile ? BedMethod::Tiled : BedMethod::Poured);
    if (p.method == BedMethod::Tiled) {
        if (scene.bed.tiled_relax == TiledRelax::Whole ||
            (scene.bed.tiled_relax == TiledRelax::Auto && derive(scene).expected_grain_count <= kWholeRelaxMaxGrains)) {
            p.relax_interior_wakes = true;
            p.relax_sleep_speed_factor = kWholeSleepSpeedFactor;
            p.relax_sleep_hold_s = kWholeSleepHoldS;
            p.relax_wake_force_factor = kWholeWakeForceFactor;
            p.block_rest_time_s = kWholeBlockRestS;
        }
        p.tile_width_m = tile;
        p.block_inserted_grains = static_cast<std::size_t>(
            std::ceil((scene.bed.packing_fraction + 0.005) * tile * tile * h / scene.grains.mean_volume_m3()));
    }
    return p;
}

SleepSettings relax_sleep_settings(const Scene& scene, const BedProtocol& protocol)
{
    Scene r = scene;
    r.run.sleeping = true;
    r.run.sleep_speed_factor = protocol.relax_sleep_speed_factor;
    r.run.sleep_hold_s = protocol.relax_sleep_hold_s;
    r.run.sleep_drift_diameters = 0.0;  // the speed alone, whatever the impact uses
    r.run.wake_speed_factor = protocol.relax_wake_speed_factor;
    r.run.wake_force_factor = protocol.relax_wake_force_factor;
    r.run.wake_shell_diameters = 0.0;
    SleepSettings z = scene_sleep_settings(r);
    // "band": the interior holds still, a fixed body to the band along the wall, whose grains settle
    // against it (and, once asleep, hold still too); the band and the interior next to it are not
    // at rest together (with every grain live they settle). "whole": the interior may wake, and the
    // whole bed comes to rest (sim/README.md, "Tiled beds"). Either way it starts from the block's
    // contacts with their history.
    z.wake = protocol.relax_interior_wakes;
    return z;
}

std::string bed_key_text(const Scene& s, const BedProtocol& p)
{
    std::string t;
    const auto line = [&t](const std::string& k, const std::string& v) { t += k + " = " + v + "\n"; };
    const auto material = [&](const std::string& role, const Material& m) {
        line(role + ".name", m.name);
        line(role + ".youngs_modulus_pa", num(m.youngs_modulus_pa));
        line(role + ".poisson_ratio", num(m.poisson_ratio));
        line(role + ".density_kg_m3", num(m.density_kg_m3));
    };
    const auto coeffs = [&](const std::string& role, const ContactCoefficients& c) {
        line(role + ".restitution", num(c.restitution));
        line(role + ".friction", num(c.friction));
        line(role + ".rolling_friction", num(c.rolling_friction));
    };
    line("protocol.version", std::to_string(p.version));
    line("bed.diameter_m", num(s.bed.diameter_m));
    line("bed.height_m", num(s.bed.height_m));
    line("bed.settle_kinetic_energy_j", num(s.bed.settle_kinetic_energy_j));
    line("bed.relax_time_s", num(s.bed.relax_time_s));
    material("grain_material", s.grain_material());
    material("wall_material", s.wall_material());
    std::string d, w;
    for (std::size_t k = 0; k < s.grains.diameters_m.size(); ++k) {
        d += (k ? "," : "") + num(s.grains.diameters_m[k]);
        w += (k ? "," : "") + num(s.grains.number_weights[k]);
    }
    line("grains.diameters_m", d);
    line("grains.number_weights", w);
    coeffs("contact.grain_grain", s.grain_grain);
    coeffs("contact.grain_wall", s.grain_wall);
    line("contact.rolling_model", to_string(s.rolling_model));
    if (s.normal_model != NormalModel::Hertz) {  // (Hertz beds keep the keys they always had)
        line("contact.normal_model", to_string(s.normal_model));
        line("contact.characteristic_velocity_m_s", num(s.characteristic_velocity_m_s.value_or(0.0)));
    }
    line("gravity_m_s2", num(s.gravity_m_s2));
    line("run.seed", std::to_string(s.run.seed));
    line("protocol.settling_friction", num(p.settling_friction));
    line("protocol.dt_s", num(p.dt_s));
    line("protocol.inserted_grains", std::to_string(p.inserted_grains));
    line("protocol.insertion_cell_factor", num(p.insertion_cell_factor));
    line("protocol.insertion_speed_m_s", num(p.insertion_speed_m_s));
    line("protocol.max_stage_time_s", num(p.max_stage_time_s));
    line("protocol.check_interval_s", num(p.check_interval_s));
    if (p.method == BedMethod::Tiled) {  // (poured beds keep the keys they always had)
        line("protocol.method", to_string(p.method));
        line("protocol.tiled_version", std::to_string(p.tiled_version));
        line("protocol.tile_width_m", num(p.tile_width_m));
        line("protocol.block_inserted_grains", std::to_string(p.block_inserted_grains));
        line("protocol.wall_band_diameters", num(p.wall_band_diameters));
        const SleepSettings z = relax_sleep_settings(s, p);  // the wall band relaxes with sleeping grains
        line("protocol.sleep_speed_m_s", num(z.speed_m_s));
        line("protocol.sleep_hold_s", num(z.hold_s));
        line("protocol.wake_speed_m_s", num(z.wake_speed_m_s));
        line("protocol.wake_force_fraction", num(z.wake_force_fraction));
        line("protocol.wake_shell_m", num(z.wake_shell_m));
        line("protocol.interior_wakes", z.wake ? "true" : "false");
        if (p.block_rest_time_s > 0.0) line("protocol.block_rest_time_s", num(p.block_rest_time_s));
    }
    return t;
}

std::string bed_key_hash(const std::string& text)
{
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (const unsigned char c : text) {
        h ^= c;
        h *= 0x100000001b3ull;
    }
    char b[17];
    std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
    return b;
}

// ---------------------------------------------------------------------------------------------
// Measurement

double surface_radius(const Scene& scene, const BedProtocol& protocol)
{
    const double R = 0.5 * scene.bed.diameter_m;
    return std::max(R - protocol.probe_margin_diameters * scene.grains.mean_diameter_m(), 0.5 * R);
}

BedMeasurement measure_bed(const Particles& g, const Scene& scene, const BedProtocol& protocol)
{
    BedMeasurement m;
    const double R = 0.5 * scene.bed.diameter_m, floor = scene.bed.height_m;
    const double d = scene.grains.mean_diameter_m();
    const double margin = protocol.probe_margin_diameters * d;
    const std::vector<double>& r = g.radius_m;
    m.surface = top_surface(g.position_m, r, surface_radius(scene, protocol), protocol.surface_cell_diameters * d);
    m.probe = ProbeRegion{R - margin, m.surface.mean_y_m + margin, floor - margin};
    m.phi = packing_fraction(g.position_m, r, m.probe);
    m.profile =
        packing_profile(g.position_m, r, R - margin, m.surface.mean_y_m, floor, protocol.profile_slab_diameters * d);
    m.max_overlap_over_diameter = max_overlap_over_diameter(g.position_m, r);
    for (std::size_t i = 0; i < g.size(); ++i) {
        const auto c = static_cast<Eigen::Index>(i);
        const double tol = 0.005 * 2.0 * r[i];
        if (std::hypot(g.position_m(0, c), g.position_m(2, c)) + r[i] > R + tol ||
            g.position_m(1, c) + r[i] > floor + tol)
            ++m.outside_container;
    }
    m.kinetic_energy_per_grain_j = g.size() ? g.kinetic_energy_j() / static_cast<double>(g.size()) : 0.0;
    return m;
}

// ---------------------------------------------------------------------------------------------
// Preparation

namespace {

using Clock = std::chrono::steady_clock;

struct StageRun {
    const BedProtocol& protocol;
    const BedProgressCallback& progress;
    double ke_criterion_j = 0.0;
    double time_offset_s = 0.0;  ///< simulated time of earlier stages
    std::size_t memory_bytes = 0;

    /// Steps until the mean kinetic energy per grain is below the criterion and at least
    /// min_time_s has passed, or max_stage_time_s. Returns whether the criterion was met.
    bool run(Solver& s, const std::string& phase, double min_time_s)
    {
        const auto steps =
            static_cast<std::uint64_t>(std::max(1.0, std::round(protocol.check_interval_s / s.config().dt_s)));
        const auto wall0 = Clock::now();
        const double t0 = s.time_s();
        std::vector<std::pair<double, double>> history;  // (t, ln KE)
        for (;;) {
            s.step(steps);
            memory_bytes = std::max(memory_bytes, s.memory_bytes());
            const Particles& p = s.particles();
            const double n = static_cast<double>(std::max<std::size_t>(p.size(), 1));
            const double ke = p.kinetic_energy_j() / n;
            const double t = s.time_s() - t0;
            history.push_back({t, std::log(std::max(ke, 1e-300))});
            const bool done = t >= min_time_s - 1e-12 && ke < ke_criterion_j;
            if (progress) {
                BedProgress b;
                b.phase = phase;
                b.time_s = time_offset_s + t;
                b.kinetic_energy_per_grain_j = ke;
                b.grains = p.size();
                for (std::size_t i = 0; i < p.size(); ++i) {
                    const auto c = static_cast<Eigen::Index>(i);
                    const double e = 0.5 * p.mass_kg[i] * p.velocity_m_s.col(c).squaredNorm() +
                                     0.5 * p.angular_velocity_rad_s.col(c).squaredNorm() / p.inv_inertia_1_kg_m2[i];
                    if (e < ke_criterion_j) ++b.grains_settled;
                }
                // Time left: exponential decay of the kinetic energy over the last ten checks.
                const double wall_per_sim = std::chrono::duration<double>(Clock::now() - wall0).count() / t;
                double left_s = -1.0;
                if (done) left_s = 0.0;
                else if (history.size() > 10) {
                    const auto& [ta, la] = history[history.size() - 11];
                    const double slope = (history.back().second - la) / (t - ta);
                    if (slope < 0.0) left_s = (history.back().second - std::log(ke_criterion_j)) / -slope;
                    if (left_s >= 0.0) left_s = std::max(left_s, min_time_s - t);
                }
                if (left_s < 0.0 && ke < ke_criterion_j) left_s = min_time_s - t;
                b.eta_s = left_s >= 0.0 ? std::min(left_s, protocol.max_stage_time_s - t) * wall_per_sim : -1.0;
                progress(b);
            }
            if (done) {
                time_offset_s += t;
                return true;
            }
            if (t >= protocol.max_stage_time_s) {
                time_offset_s += t;
                return false;
            }
        }
    }
};

/// The store's grains in id order as spheres, keeping those for which keep(index) is true.
template <class Keep>
std::vector<Sphere> spheres_of(const Particles& p, double density_kg_m3, Keep keep)
{
    std::vector<std::size_t> by_id(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) by_id[p.id[i]] = i;
    std::vector<Sphere> out;
    out.reserve(p.size());
    for (const std::size_t i : by_id) {
        if (!keep(i)) continue;
        const auto c = static_cast<Eigen::Index>(i);
        out.push_back(Sphere{p.position_m.col(c), p.velocity_m_s.col(c), p.angular_velocity_rad_s.col(c), p.radius_m[i],
                             density_kg_m3, p.type[i]});
    }
    return out;
}

}  // namespace

InsertionSpec protocol_insertion(const Scene& scene, const BedProtocol& protocol, std::size_t grain_count)
{
    InsertionSpec ins;
    ins.floor_y_m = scene.bed.height_m;
    ins.grain_count = grain_count;
    ins.diameters_m = scene.grains.diameters_m;
    ins.number_weights = scene.grains.number_weights;
    ins.density_kg_m3 = scene.grain_material().density_kg_m3;
    ins.type = kGrainType;
    ins.seed = scene.run.seed;
    ins.cell_factor = protocol.insertion_cell_factor;
    ins.initial_speed_m_s = protocol.insertion_speed_m_s;
    return ins;
}

SolverConfig with_settling_friction(SolverConfig config, const Scene& scene, const BedProtocol& protocol)
{
    ContactCoefficients c = scene.grain_grain;
    c.friction = protocol.settling_friction;
    config.contacts.set(kGrainType, kGrainType, c);
    return config;
}

PreparedBed prepare_bed(const Scene& scene, const BedProtocol& protocol, const BedProgressCallback& progress)
{
    if (protocol.method == BedMethod::Tiled) return prepare_tiled_bed(scene, protocol, progress);
    SolverConfig base = scene_solver_config(scene);
    base.dt_s = protocol.dt_s;
    const SolverConfig settling = with_settling_friction(base, scene, protocol);

    const double rho = scene.grain_material().density_kg_m3;
    InsertionSpec ins = protocol_insertion(scene, protocol, protocol.inserted_grains);
    ins.container_radius_m = 0.5 * scene.bed.diameter_m;

    PreparedBed out;
    out.inserted_grains = protocol.inserted_grains;
    StageRun stage{protocol, progress, scene.bed.settle_kinetic_energy_j};
    bool settled = true;
    Particles grains;
    {
        Particles inserted;
        inserted.append(grid_insertion(ins));
        Solver fall(settling, std::move(inserted));
        settled &= stage.run(fall, "settle", 0.0);
        Solver restored(base, fall.particles());
        settled &= stage.run(restored, "restore friction", 0.0);
        grains = restored.particles();
    }
    // The settled column must reach h_bed everywhere in the centre, with a grain to spare.
    const double d = scene.grains.mean_diameter_m();
    const SurfaceStats top = top_surface(grains.position_m, grains.radius_m, surface_radius(scene, protocol),
                                         protocol.surface_cell_diameters * d);
    out.column_surface = top;
    if (!(top.mean_y_m + 2.0 * top.std_m < -0.5 * d))
        throw NumericalError("bed: the settled grains reach only " + num(scene.bed.height_m - top.mean_y_m) +
                             " m above the floor, not h_bed = " + num(scene.bed.height_m) +
                             " m with a margin: insert more grains (the packing came out looser than expected)");
    // Flat cut: delete every grain reaching above the surface y = 0.
    Particles cut;
    cut.append(spheres_of(grains, rho, [&](std::size_t i) {
        return grains.position_m(1, static_cast<Eigen::Index>(i)) - grains.radius_m[i] >= 0.0;
    }));
    Solver relax(base, std::move(cut));
    settled &= stage.run(relax, "relax", scene.bed.relax_time_s);
    out.grains = Particles{};
    out.grains.append(spheres_of(relax.particles(), rho, [](std::size_t) { return true; }));
    out.contacts = relax.contact_history();  // ids 0..N-1: the cut's order, which out.grains keeps
    out.simulated_time_s = stage.time_offset_s;
    out.settled = settled;
    out.solver_memory_bytes = stage.memory_bytes;
    out.measurement = measure_bed(out.grains, scene, protocol);
    return out;
}

}  // namespace cratersim::sim
