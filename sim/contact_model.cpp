// SPDX-License-Identifier: MIT
// Contact table: pair constants from materials and coefficients; the scene's three types.
#include "sim/contact_model.h"

#include <cmath>

#include "core/check.h"
#include "core/errors.h"

namespace cratersim::sim {

ContactTable::ContactTable(std::vector<Material> materials, std::vector<std::string> names, ContactModel model,
                           double characteristic_velocity_m_s)
    : count_(materials.size()),
      model_(model),
      characteristic_velocity_m_s_(characteristic_velocity_m_s),
      materials_(std::move(materials)),
      names_(std::move(names))
{
    // Tables are made by code from a validated scene (core/scene.cpp refuses every value refused
    // here, with its file and line): what fails here is a bug.
    CRATERSIM_CHECK(count_ > 0 && count_ <= 256, "a contact table needs 1 to 256 types");
    // The scene validator refuses a Hooke scene without its velocity (core/scene.cpp).
    CRATERSIM_CHECK(model_.normal != NormalModel::Hooke || characteristic_velocity_m_s_ > 0.0,
                    "the Hooke law needs a characteristic velocity > 0");
    names_.resize(count_);
    for (std::size_t t = 0; t < count_; ++t) {
        const Material& m = materials_[t];
        if (names_[t].empty()) names_[t] = m.name.empty() ? "type" + std::to_string(t) : m.name;
        // LIGGGHTS's sanity checks (docs/contact-model.md, section 4 'Material checks').
        CRATERSIM_CHECK(m.youngs_modulus_pa >= kMinYoungsModulusPa && m.poisson_ratio >= 0.0 &&
                            m.poisson_ratio < kMaxPoissonRatio && m.density_kg_m3 > 0.0,
                        "material '" + m.name + "' needs E >= 5e6 Pa, 0 <= nu < 0.5, rho > 0");
    }
    params_.assign(count_ * count_, PairParams{});
    coefficients_.assign(count_ * count_, ContactCoefficients{});
}

void ContactTable::set(TypeId a, TypeId b, const ContactCoefficients& c)
{
    CRATERSIM_CHECK(a < count_ && b < count_, "contact type out of range");
    CRATERSIM_CHECK(
        c.restitution > kMinRestitution && c.restitution <= 1.0 && c.friction >= 0.0 && c.rolling_friction >= 0.0,
        "contact " + names_[a] + "-" + names_[b] +
            ": need 0.05 < restitution <= 1, friction >= 0, rolling_friction >= 0");
    PairParams p;
    p.youngs_eff_pa = effective_youngs_modulus(materials_[a], materials_[b]);
    p.shear_eff_pa = effective_shear_modulus(materials_[a], materials_[b]);
    p.friction = c.friction;
    p.rolling_friction = c.rolling_friction;
    switch (model_.normal) {
        case NormalModel::Hertz:
            // LIGGGHTS hard-codes sqrt(5/6) = 0.912870929175...
            p.damping_factor = -2.0 * std::sqrt(5.0 / 6.0) * restitution_beta(c.restitution);
            p.sn_factor = 2.0 * p.youngs_eff_pa;
            p.st_factor = 8.0 * p.shear_eff_pa;
            p.kn_factor = 4.0 / 3.0 * p.youngs_eff_pa;
            p.tangential_damping_factor = p.damping_factor * std::sqrt(p.st_factor / p.sn_factor);
            break;
        case NormalModel::Hooke: {
            // LIGGGHTS: kn = 16/15 sqrt(R*) E* (15 m* V^2 / (16 sqrt(R*) E*))^(1/5), kt = kn,
            // gamma_n = sqrt(4 m* kn / (1 + (pi / ln e)^2)) = -2 beta sqrt(kn m*), gamma_t = gamma_n.
            const double v = characteristic_velocity_m_s_;
            p.hooke_stiffness = 16.0 / 15.0 * std::pow(p.youngs_eff_pa, 0.8) * std::pow(15.0 * v * v / 16.0, 0.2);
            p.damping_factor = -2.0 * restitution_beta(c.restitution);
            p.tangential_damping_factor = p.damping_factor;
            break;
        }
    }
    p.defined = true;
    for (auto [i, j] : {std::pair{a, b}, std::pair{b, a}}) {
        params_[i * count_ + j] = p;
        coefficients_[i * count_ + j] = c;
    }
}

ContactTable scene_contact_table(const Scene& s)
{
    ContactTable t({s.grain_material(), s.projectile_material(), s.wall_material()}, {"grain", "projectile", "wall"},
                   s.contact_model(), s.characteristic_velocity_m_s.value_or(0.0));
    t.set(kGrainType, kGrainType, s.grain_grain);
    t.set(kGrainType, kProjectileType, s.grain_projectile);
    t.set(kProjectileType, kProjectileType, s.grain_projectile);
    t.set(kGrainType, kWallType, s.grain_wall);
    t.set(kProjectileType, kWallType, s.projectile_wall);
    return t;
}

}  // namespace cratersim::sim
