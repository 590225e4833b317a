// SPDX-License-Identifier: MIT
// Shared fixtures of the sim tests: the paper's materials and small hand-made configurations.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "core/material.h"
#include "sim/solver.h"

namespace cratersim::sim::test {

inline const Material kSand{"sand", 1.0e8, 0.3, 2600.0};
inline const Material kSteelWall{"steel_wall", 2.0e11, 0.3, 7865.0};
inline const Material kSteelProjectile{"steel_projectile", 2.0e10, 0.3, 7865.0};

/// Types: 0 grain (sand), 1 wall (steel), 2 projectile; one set of coefficients for every pair.
/// `normal`: the normal law; `v_char`: the Hooke law's characteristic velocity.
inline SolverConfig basic_config(double e, double mu, double mu_r, RollingModel rolling, double dt,
                                 NormalModel normal = NormalModel::Hertz, double v_char = 0.0)
{
    SolverConfig c;
    ContactModel model;
    model.normal = normal;
    model.rolling = rolling;
    c.contacts = ContactTable({kSand, kSteelWall, kSteelProjectile}, {"grain", "wall", "projectile"}, model, v_char);
    const ContactCoefficients k{e, mu, mu_r};
    for (TypeId a = 0; a < 3; ++a)
        for (TypeId b = a; b < 3; ++b) c.contacts.set(a, b, k);
    c.dt_s = dt;
    c.gravity_m_s2 = Eigen::Vector3d::Zero();
    c.threads = 1;
    return c;
}

/// Every law the slot tables give (each normal entry with each rolling entry).
inline std::vector<ContactModel> all_contact_models()
{
    std::vector<ContactModel> out;
    for (const auto& [n_name, normal] : sub_model_names<NormalModel>())
        for (const auto& [r_name, rolling] : sub_model_names<RollingModel>()) {
            ContactModel m;
            m.normal = normal;
            m.rolling = rolling;
            out.push_back(m);
        }
    return out;
}

inline Sphere grain(const Eigen::Vector3d& x, const Eigen::Vector3d& v, double r = 1.25e-3,
                    const Eigen::Vector3d& w = Eigen::Vector3d::Zero())
{
    return Sphere{x, v, w, r, kSand.density_kg_m3, 0};
}

}  // namespace cratersim::sim::test
