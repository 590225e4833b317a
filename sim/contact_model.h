// SPDX-License-Identifier: MIT
// Contact coefficients per pair of contact types, as LIGGGHTS 3.8 `pair gran model hertz|hooke
// tangential history` with `rolling_friction cdt|epsd2` (docs/contact-model.md, sections 3-5 and 10).
// Types are rows of one table shared by particles and walls; the table also holds the law
// (core/contact_models.h), as its coefficients depend on it.
#pragma once

#include <iterator>
#include <string>
#include <vector>

#include "core/contact_models.h"
#include "core/material.h"
#include "core/scene.h"
#include "sim/particles.h"

namespace cratersim::sim {

/// Per-pair constants of the contact law, derived once from materials and coefficients. The law's
/// loops read the fields listed in kLaneCoefficients (copied into the batches' lanes).
struct PairParams {
    double youngs_eff_pa = 0.0;  ///< E*, 1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j
    double shear_eff_pa = 0.0;  ///< G*, 1/G* = 2(2-nu_i)(1+nu_i)/E_i + 2(2-nu_j)(1+nu_j)/E_j
    /// gamma_n = damping_factor sqrt(k_d m*), k_d the normal law's damping stiffness: Hertz
    /// -2 sqrt(5/6) beta with k_d = S_n; Hooke -2 beta with k_d = kn (beta < 0, so both >= 0)
    double damping_factor = 0.0;
    double friction = 0.0;  ///< Coulomb mu
    double rolling_friction = 0.0;  ///< mu_r
    // Factors of sqrt(R* deltan) in the contact law, precomputed (same values as computed inline).
    double sn_factor = 0.0;  ///< 2 E*
    double st_factor = 0.0;  ///< 8 G* (also kt)
    double kn_factor = 0.0;  ///< 4/3 E*
    /// gamma_t = this sqrt(k_d m*). Hertz: damping_factor sqrt(st_factor / sn_factor), the same as
    /// damping_factor sqrt(S_t m*) to round-off, with one square root per contact fewer; Hooke:
    /// damping_factor (gamma_t = gamma_n, LIGGGHTS's tangential_damping on).
    double tangential_damping_factor = 0.0;
    /// Hooke: kn = hooke_stiffness (R*^2 m*)^(1/5), i.e. 16/15 E*^(4/5) (15 V^2 / 16)^(1/5); 0 for Hertz
    double hooke_stiffness = 0.0;
    bool defined = false;
};

/// The PairParams fields the law reads, in the order the batches store them (one row each).
/// A sub-model with a coefficient of its own adds its field here.
inline constexpr double PairParams::*kLaneCoefficients[] = {
    &PairParams::sn_factor,
    &PairParams::st_factor,
    &PairParams::kn_factor,
    &PairParams::damping_factor,
    &PairParams::tangential_damping_factor,
    &PairParams::friction,
    &PairParams::rolling_friction,
    &PairParams::hooke_stiffness,
};
inline constexpr int kLaneCoefficientCount = static_cast<int>(std::size(kLaneCoefficients));

/// Materials of each contact type and the coefficients of each pair of types.
class ContactTable {
public:
    ContactTable() = default;
    /// One type per material, in order; `names[t]` names type t (e.g. "grain", "projectile", "wall").
    /// `model`: the law; `characteristic_velocity_m_s`: V of the Hooke stiffness (> 0 for Hooke).
    ContactTable(std::vector<Material> materials, std::vector<std::string> names, ContactModel model = {},
                 double characteristic_velocity_m_s = 0.0);

    /// Sets the coefficients of types a and b (both orders).
    /// \throws LogicError when e is outside (0.05, 1], mu or mu_r negative, or a type unknown (the
    /// scene validator refuses such values first, with their file and line).
    void set(TypeId a, TypeId b, const ContactCoefficients& c);

    const ContactModel& model() const { return model_; }
    double characteristic_velocity_m_s() const { return characteristic_velocity_m_s_; }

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
    ContactModel model_;
    double characteristic_velocity_m_s_ = 0.0;
    std::vector<Material> materials_;
    std::vector<std::string> names_;
    std::vector<PairParams> params_;
    std::vector<ContactCoefficients> coefficients_;
};

/// Contact types of a scene: grain, projectile, wall, in that order.
enum SceneType : TypeId { kGrainType = 0, kProjectileType = 1, kWallType = 2 };

/// The table of a scene: its law, types kGrainType, kProjectileType, kWallType with the scene's
/// materials and its grain_grain, grain_projectile, grain_wall and projectile_wall coefficients
/// (projectile-projectile uses grain_projectile).
ContactTable scene_contact_table(const Scene& scene);

}  // namespace cratersim::sim
