// SPDX-License-Identifier: MIT
// Hertz-Mindlin contact coefficients per pair of contact types, as LIGGGHTS 3.8
// `pair gran model hertz tangential history` with `rolling_friction cdt|epsd2`
// (docs/contact-model.md, sections 3-5). Types are rows of one table shared by particles and walls.
#pragma once

#include <string>
#include <vector>

#include "core/material.h"
#include "core/scene.h"
#include "sim/particles.h"

namespace cratersim::sim {

/// Per-pair constants of the contact law, derived once from materials and coefficients.
struct PairParams {
    double youngs_eff_pa = 0.0;   ///< E*, 1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j
    double shear_eff_pa = 0.0;    ///< G*, 1/G* = 2(2-nu_i)(1+nu_i)/E_i + 2(2-nu_j)(1+nu_j)/E_j
    double damping_factor = 0.0;  ///< -2 sqrt(5/6) beta (>= 0); gamma = damping_factor sqrt(S m*)
    double friction = 0.0;        ///< Coulomb mu
    double rolling_friction = 0.0;  ///< mu_r
    // Factors of sqrt(R* deltan) in the contact law, precomputed (same values as computed inline).
    double sn_factor = 0.0;  ///< 2 E*
    double st_factor = 0.0;  ///< 8 G* (also kt)
    double kn_factor = 0.0;  ///< 4/3 E*
    /// damping_factor sqrt(st_factor / sn_factor): gamma_t = this sqrt(S_n m*), the same as
    /// damping_factor sqrt(S_t m*) to round-off, with one square root per contact fewer.
    double tangential_damping_factor = 0.0;
    bool defined = false;
};

/// Materials of each contact type and the coefficients of each pair of types.
class ContactTable {
public:
    ContactTable() = default;
    /// One type per material, in order; `names[t]` names type t (e.g. "grain", "projectile", "wall").
    ContactTable(std::vector<Material> materials, std::vector<std::string> names);

    /// Sets the coefficients of types a and b (both orders).
    /// \throws InputError when e is outside (0.05, 1], mu or mu_r negative, or a type unknown.
    void set(TypeId a, TypeId b, const ContactCoefficients& c);

    const PairParams& params(TypeId a, TypeId b) const { return params_[a * count_ + b]; }
    /// All pairs, row-major: params(a, b) is entry a * type_count() + b.
    const PairParams* params_data() const { return params_.data(); }
    const ContactCoefficients& coefficients(TypeId a, TypeId b) const { return coefficients_[a * count_ + b]; }
    const Material& material(TypeId t) const { return materials_.at(t); }
    const std::string& name(TypeId t) const { return names_.at(t); }
    const std::vector<std::string>& names() const { return names_; }
    std::size_t type_count() const { return count_; }

private:
    std::size_t count_ = 0;
    std::vector<Material> materials_;
    std::vector<std::string> names_;
    std::vector<PairParams> params_;
    std::vector<ContactCoefficients> coefficients_;
};

/// Contact types of a scene: grain, projectile, wall, in that order.
enum SceneType : TypeId { kGrainType = 0, kProjectileType = 1, kWallType = 2 };

/// The table of a scene: types kGrainType, kProjectileType, kWallType with the scene's materials
/// and its grain_grain, grain_projectile, grain_wall and projectile_wall coefficients
/// (projectile-projectile uses grain_projectile).
ContactTable scene_contact_table(const Scene& scene);

/// History values a contact needs: 3 for the tangential spring, plus 3 for the EPSD2 rolling spring.
constexpr int history_width(RollingModel m) { return m == RollingModel::Epsd2 ? 6 : 3; }

}  // namespace cratersim::sim
