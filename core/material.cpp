// SPDX-License-Identifier: MIT
// Contact time scales of elastic spheres (Hertz theory; Rayleigh-wave estimate of Derakhshani et al.).
#include "core/material.h"

#include <cmath>
#include <numbers>

namespace cratersim {

double effective_youngs_modulus(const Material& a, const Material& b)
{
    const double inv = (1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus_pa +
                       (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus_pa;
    return 1.0 / inv;
}

double effective_shear_modulus(const Material& a, const Material& b)
{
    const double inv = 2.0 * (2.0 - a.poisson_ratio) * (1.0 + a.poisson_ratio) / a.youngs_modulus_pa +
                       2.0 * (2.0 - b.poisson_ratio) * (1.0 + b.poisson_ratio) / b.youngs_modulus_pa;
    return 1.0 / inv;
}

double rayleigh_time(const Material& m, double radius_m)
{
    return std::numbers::pi * radius_m * std::sqrt(m.density_kg_m3 / m.shear_modulus_pa()) /
           (0.1631 * m.poisson_ratio + 0.8766);
}

double hertz_contact_time(double effective_mass_kg, double effective_radius_m, double effective_modulus_pa,
                          double impact_speed_m_s)
{
    // Dimensions: kg^2 / (m Pa^2 m/s) = s^5. (The R*^2 of some write-ups is a typo: it gives s^5/m.)
    const double m2 = effective_mass_kg * effective_mass_kg;
    const double re2 = effective_radius_m * effective_modulus_pa * effective_modulus_pa;
    return 2.87 * std::pow(m2 / (re2 * impact_speed_m_s), 0.2);
}

double hertz_max_overlap(double m, double r, double e, double v)
{
    return std::pow(15.0 * m * v * v / (16.0 * e * std::sqrt(r)), 0.4);
}

double restitution_beta(double restitution)
{
    const double l = std::log(restitution);
    return l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}

}  // namespace cratersim
