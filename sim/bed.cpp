// SPDX-License-Identifier: MIT
// Scene configuration, lattice packings and settling.
#include "sim/bed.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/errors.h"

namespace cratersim::sim {

SolverConfig scene_solver_config(const Scene& s)
{
    SolverConfig c;
    c.contacts = scene_contact_table(s);
    c.gravity_m_s2 = Eigen::Vector3d(0.0, s.gravity_m_s2, 0.0);
    c.dt_s = s.run.dt_s;
    c.threads = s.run.threads;
    c.walls.push_back(Wall::plane(Eigen::Vector3d(0.0, s.bed.height_m, 0.0), -Eigen::Vector3d::UnitY(), kWallType));
    c.walls.push_back(
        Wall::cylinder(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY(), 0.5 * s.bed.diameter_m, kWallType));
    return c;
}

std::vector<Sphere> lattice_packing(const PackingSpec& spec)
{
    if (spec.diameters_m.empty() || spec.diameters_m.size() != spec.number_weights.size())
        throw InputError("packing: diameters and weights must be non-empty and of equal length");
    const double d_max = *std::max_element(spec.diameters_m.begin(), spec.diameters_m.end());
    const double s = spec.spacing_factor * d_max;  // nearest-neighbour distance
    const double a = s * std::sqrt(2.0);  // FCC cube edge
    const double r_in = spec.container_radius_m - 0.5 * s;
    if (!(r_in > 0.0)) throw InputError("packing: container too small for one grain");
    const double total_w = std::accumulate(spec.number_weights.begin(), spec.number_weights.end(), 0.0);
    const double jitter = 0.45 * (s - d_max) / std::sqrt(3.0);
    const Eigen::Vector3d basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
    SplitMix64 rng(spec.seed);
    std::vector<Sphere> out;
    out.reserve(spec.grain_count);
    const int half = static_cast<int>(std::ceil(r_in / a)) + 1;
    for (int layer = 0; out.size() < spec.grain_count; ++layer) {
        // Two sub-layers per cube layer (basis y = 0 and y = 0.5), each filled before the next.
        for (int sub = 0; sub < 2 && out.size() < spec.grain_count; ++sub)
            for (int iz = -half; iz <= half && out.size() < spec.grain_count; ++iz)
                for (int ix = -half; ix <= half && out.size() < spec.grain_count; ++ix)
                    for (const Eigen::Vector3d& e : basis) {
                        if ((e.y() > 0.25) != (sub == 1)) continue;
                        const double x = (ix + e.x()) * a, z = (iz + e.z()) * a;
                        if (x * x + z * z > r_in * r_in) continue;
                        const double y = spec.floor_y_m - 0.5 * s - (layer + e.y()) * a;
                        Sphere g;
                        g.position_m =
                            Eigen::Vector3d(x + jitter * (2 * rng.uniform() - 1), y + jitter * (2 * rng.uniform() - 1),
                                            z + jitter * (2 * rng.uniform() - 1));
                        g.radius_m = 0.5 * spec.diameters_m[draw_weighted(spec.number_weights, total_w, rng)];
                        g.density_kg_m3 = spec.density_kg_m3;
                        g.type = spec.type;
                        out.push_back(g);
                        if (out.size() == spec.grain_count) break;
                    }
    }
    return out;
}

std::size_t draw_weighted(const std::vector<double>& weights, double total, SplitMix64& rng)
{
    double u = rng.uniform() * total;
    std::size_t k = 0;
    while (k + 1 < weights.size() && u >= weights[k]) u -= weights[k++];
    return k;
}

SettleResult settle(Solver& solver, double ke_per_particle, double max_time_s, std::uint64_t check_steps)
{
    SettleResult r;
    const double t0 = solver.time_s();
    const double n = static_cast<double>(std::max<std::size_t>(solver.particles().size(), 1));
    for (;;) {
        solver.step(check_steps);
        r.kinetic_energy_per_particle_j = solver.particles().kinetic_energy_j() / n;
        r.time_s = solver.time_s() - t0;
        if (r.kinetic_energy_per_particle_j < ke_per_particle) {
            r.settled = true;
            return r;
        }
        if (r.time_s >= max_time_s) return r;
    }
}

}  // namespace cratersim::sim
