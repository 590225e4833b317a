// SPDX-License-Identifier: MIT
// Scene -> solver configuration, grain packings and settling: the reusable pieces of bed
// preparation (the full protocol of the paper, section II, builds on these).
#pragma once

#include <cstdint>
#include <vector>

#include "core/scene.h"
#include "sim/particles.h"
#include "sim/solver.h"

namespace cratersim::sim {

/// The scene's solver configuration: contact table (grain, projectile, wall types), rolling
/// model, gravity +g y, dt, threads, and the container: a bottom plane at depth y = bed.height_m
/// (normal -y) and a cylinder of radius bed.diameter_m / 2 around the y axis.
SolverConfig scene_solver_config(const Scene& scene);

/// Grains on a jittered face-centred cubic lattice inside a vertical cylinder, from the floor up.
struct PackingSpec {
    double container_radius_m = 0.0;  ///< cylinder around the y axis
    double floor_y_m = 0.0;  ///< bottom plane (y down): grains at y < floor
    std::size_t grain_count = 0;
    std::vector<double> diameters_m;  ///< discrete diameters...
    std::vector<double> number_weights;  ///< ...and their relative numbers
    double density_kg_m3 = 0.0;
    TypeId type = kGrainType;
    std::uint64_t seed = 1;
    double spacing_factor = 1.02;  ///< nearest-neighbour lattice distance / largest diameter
};

/// Deterministic for a given spec on any platform (own generator, no std distributions).
/// \throws InputError for an empty distribution or a container too small for one grain.
std::vector<Sphere> lattice_packing(const PackingSpec& spec);

struct SettleResult {
    double time_s = 0.0;  ///< simulated time spent
    double kinetic_energy_per_particle_j = 0.0;
    bool settled = false;
};

/// Steps until the mean kinetic energy per particle falls below `kinetic_energy_per_particle_j`
/// (tested every `check_steps`) or `max_time_s` of simulated time has passed.
SettleResult settle(Solver& solver, double kinetic_energy_per_particle_j, double max_time_s,
                    std::uint64_t check_steps = 500);

/// A small deterministic generator (splitmix64) for packings: same numbers on every platform.
class SplitMix64 {
public:
    explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
    std::uint64_t next()
    {
        std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    /// Uniform in [0, 1).
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

private:
    std::uint64_t state_;
};

/// Index k drawn with probability weights[k] / total (total: the sum of the weights); one draw of
/// `rng`. The packings draw grain sizes with it.
std::size_t draw_weighted(const std::vector<double>& weights, double total, SplitMix64& rng);

}  // namespace cratersim::sim
