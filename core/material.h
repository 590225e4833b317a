// SPDX-License-Identifier: MIT
// Elastic material properties and the contact time scales derived from them (Hertz-Mindlin as in
// LIGGGHTS 3.8; docs/contact-model.md, sections 3 'Effective properties' and 11 'Time scales').
// Shared by scene validation and sim.
#pragma once

#include <string>

namespace cratersim {

/// The limits of the contact law's inputs (LIGGGHTS 3.8's sanity checks, docs/contact-model.md,
/// section 4 'Material checks'): one source, read by the scene validator (so that `cratersim
/// check` refuses with file:line what the solver could not take) and by the contact table.
inline constexpr double kMinYoungsModulusPa = 5e6;  ///< E >= this
inline constexpr double kMaxPoissonRatio = 0.5;  ///< 0 <= nu < this
inline constexpr double kMinRestitution = 0.05;  ///< this < e <= 1
/// Largest dt accepted by validation, as a fraction of the critical (smallest) Rayleigh time; a
/// run that blows up suggests a dt below it.
inline constexpr double kMaxDtOverRayleigh = 0.2;

/// An elastic, isotropic material.
struct Material {
    std::string name;
    double youngs_modulus_pa = 0.0;  ///< E, in Pa
    double poisson_ratio = 0.0;  ///< nu, dimensionless, in [0, 0.5)
    double density_kg_m3 = 0.0;  ///< rho, in kg/m^3

    /// Shear modulus G = E / (2 (1 + nu)), in Pa.
    double shear_modulus_pa() const { return youngs_modulus_pa / (2.0 * (1.0 + poisson_ratio)); }
    bool operator==(const Material&) const = default;
};

/// Effective Young's modulus of a contact, 1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j, in Pa.
double effective_youngs_modulus(const Material& a, const Material& b);

/// Effective shear modulus of a contact, 1/G* = 2(2-nu_i)(1+nu_i)/E_i + 2(2-nu_j)(1+nu_j)/E_j, in Pa.
double effective_shear_modulus(const Material& a, const Material& b);

/// Rayleigh time of a sphere of `radius_m` (m): T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766), in s.
/// The time a Rayleigh surface wave needs to cross the sphere; DEM time steps are chosen as a
/// fraction of the smallest one.
double rayleigh_time(const Material& m, double radius_m);

/// Duration of an elastic Hertz collision, 2.87 (m*^2 / (R* E*^2 v))^(1/5), in s.
/// \param effective_mass_kg m*, \param effective_radius_m R*, \param effective_modulus_pa E*,
/// \param impact_speed_m_s normal approach speed v (> 0).
double hertz_contact_time(double effective_mass_kg, double effective_radius_m, double effective_modulus_pa,
                          double impact_speed_m_s);

/// Largest overlap of an elastic Hertz collision, (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), in m
/// (arguments as hertz_contact_time).
double hertz_max_overlap(double effective_mass_kg, double effective_radius_m, double effective_modulus_pa,
                         double impact_speed_m_s);

/// LIGGGHTS damping factor beta = ln e / sqrt(ln^2 e + pi^2) (<= 0) for restitution e in (0, 1].
double restitution_beta(double restitution);

}  // namespace cratersim
