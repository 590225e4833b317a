// SPDX-License-Identifier: MIT
// The particle store of the DEM solver: structure of arrays, one column (or entry) per sphere,
// addressed by index. Plain contiguous arrays, so that a GPU backend can share the same layout.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/fields.h"

namespace cratersim::sim {

/// Index of a particle in the store. 32 bits: up to 4e9 particles, far above the paper's 1e6.
using ParticleIndex = std::uint32_t;
/// Contact type of a particle or wall: row/column of the ContactTable. 8 bits: up to 256 types.
using TypeId = std::uint8_t;

/// One solid sphere to insert, in SI units.
struct Sphere {
    Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
    Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
    Eigen::Vector3d angular_velocity_rad_s = Eigen::Vector3d::Zero();
    double radius_m = 0.0;
    double density_kg_m3 = 0.0;
    TypeId type = 0;
    /// Held in place (a glued base grain): see Particles::fixed().
    bool fixed = false;
};

/// Spheres as structure of arrays. The solver may reorder particles (sort by cell); `id` is the
/// stable identity of each particle (its insertion index) and follows it through reorders.
struct Particles {
    Eigen::Matrix3Xd position_m;  ///< centres, scene frame (y down)
    Eigen::Matrix3Xd velocity_m_s;
    Eigen::Matrix3Xd angular_velocity_rad_s;
    Eigen::Matrix3Xd force_n;  ///< contact force of the last step (no gravity), in N
    Eigen::Matrix3Xd torque_n_m;  ///< contact torque of the last step, in N m
    std::vector<double> radius_m;
    std::vector<double> mass_kg;
    std::vector<double> inv_mass_1_kg;  ///< 1 / m, in 1/kg; 0 for a fixed particle
    std::vector<double> inv_inertia_1_kg_m2;  ///< 1 / I, I = 2/5 m R^2 (solid sphere), in 1/(kg m^2); 0 if fixed
    std::vector<TypeId> type;
    std::vector<std::uint32_t> id;
    // Sleeping grains (SolverConfig::sleep; all zero when it is off).
    /// 0 awake; 1 asleep, held at rest (v = omega = 0), not integrated, woken against sleep_force_n;
    /// 2 asleep, its wake reference taken at its next force evaluation (what to set from outside);
    /// kHeld (3) asleep for good: never woken (a fixed body; Solver::hold_sleepers).
    std::vector<std::uint8_t> asleep;
    static constexpr std::uint8_t kHeld = 3;
    std::vector<std::uint32_t> quiet_steps;  ///< consecutive steps below the sleep speed (saturates)
    Eigen::Matrix3Xd sleep_force_n;  ///< contact force when it fell asleep (its wake reference), in N
    Eigen::Matrix3Xd wake_impulse_n_s;  ///< sum of (force - sleep_force) dt while asleep, in N s
    /// Where the grain's quiet steps began (SleepSettings::drift_m: a quiet grain stays within that of it), in m.
    Eigen::Matrix3Xd quiet_anchor_m;

    std::size_t size() const { return radius_m.size(); }
    /// A fixed particle (inv_mass_1_kg = inv_inertia_1_kg_m2 = 0) is held in place, like a grain
    /// glued to the floor (LIGGGHTS: a frozen particle): neither contacts nor gravity move it, and
    /// its mass and radius still enter m* and R* of its contacts. Not kept by GrainField conversion.
    bool fixed(std::size_t i) const { return inv_mass_1_kg[i] == 0.0; }

    /// Appends spheres (one resize of every column); ids continue from size().
    void append(const std::vector<Sphere>& spheres);
    /// Appends one sphere and returns its id. Copies every column: use append() for many.
    std::uint32_t add(const Sphere& sphere);

    /// Reorders every column: new particle k is old particle `order[k]`. `scratch` avoids
    /// allocation when reused. `threads` > 1: the copies are split over that many threads (the
    /// same result).
    void permute(const std::vector<ParticleIndex>& order, Particles& scratch, int threads = 1);
    /// Moves some particles only: new particle k (k < order.size()) is old particle `order[k]`, and
    /// new particle moves[m].first is old particle moves[m].second; every other slot keeps its
    /// particle. The sources must be a permutation of the destinations. O(order + moves), with
    /// `scratch` reused.
    void rearrange(const std::vector<ParticleIndex>& order,
                   const std::vector<std::pair<ParticleIndex, ParticleIndex>>& moves, Particles& scratch);

    /// Total kinetic energy (translation + rotation), in J, summed in fixed-size blocks so that the
    /// result does not depend on the thread count.
    double kinetic_energy_j() const;

    /// Every column, for checkpoints: StateWriter or StateReader (sim/state_archive.h).
    template <class Archive>
    void serialize(Archive& a)
    {
        a.tag(0x50415254u);  // "PART"
        a.matrix(position_m);
        a.matrix(velocity_m_s);
        a.matrix(angular_velocity_rad_s);
        a.matrix(force_n);
        a.matrix(torque_n_m);
        a.vector(radius_m);
        a.vector(mass_kg);
        a.vector(inv_mass_1_kg);
        a.vector(inv_inertia_1_kg_m2);
        a.vector(type);
        a.vector(id);
        a.vector(asleep);
        a.vector(quiet_steps);
        a.matrix(sleep_force_n);
        a.matrix(wake_impulse_n_s);
        a.matrix(quiet_anchor_m);
    }
};

/// Converts to the grain-field value type. `type_names[t]` names type t; material ids in the field
/// index `field.material_names`, which lists the types present, in type order.
GrainField to_grain_field(const Particles& p, const std::vector<std::string>& type_names, double time_s);

/// Builds a store from a grain field. `density_by_material[m]` is the density of the field's
/// material m, in kg/m^3; `type_by_material[m]` is its contact type.
Particles from_grain_field(const GrainField& field, const std::vector<double>& density_by_material,
                           const std::vector<TypeId>& type_by_material);

}  // namespace cratersim::sim
