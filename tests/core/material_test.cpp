// SPDX-License-Identifier: MIT
// Contact time scales against hand-computed values for the paper's materials.
#include <cmath>

#include <gtest/gtest.h>

#include "core/material.h"

namespace cratersim {
namespace {

const Material kSand{"sand", 1.0e8, 0.3, 2600.0};
const Material kSteel{"steel", 2.0e10, 0.3, 7865.0};

TEST(Material, EffectiveModuliOfIdenticalMaterials)
{
    // 1/E* = 2 (1 - nu^2) / E ; 1/G* = 4 (2 - nu)(1 + nu) / E.
    EXPECT_DOUBLE_EQ(effective_youngs_modulus(kSand, kSand), 1.0e8 / (2.0 * 0.91));
    EXPECT_DOUBLE_EQ(effective_shear_modulus(kSand, kSand), 1.0e8 / (4.0 * 1.7 * 1.3));
}

TEST(Material, RayleighTimeOfSmallestSandGrain)
{
    // T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu)); R = 1.05 mm.
    const double g = 1.0e8 / 2.6;
    const double expected = M_PI * 1.05e-3 * std::sqrt(2600.0 / g) / (0.1631 * 0.3 + 0.8766);
    EXPECT_NEAR(rayleigh_time(kSand, 1.05e-3), expected, 1e-15);
    // The paper's dt = 2e-6 s is "less than 10 % of the Rayleigh time".
    EXPECT_LT(2e-6 / rayleigh_time(kSand, 1.05e-3), 0.10);
}

TEST(Material, HertzContactTimeScalesAsVelocityToMinusOneFifth)
{
    const double t1 = hertz_contact_time(1e-5, 1e-3, 5e7, 1.0);
    const double t32 = hertz_contact_time(1e-5, 1e-3, 5e7, 32.0);
    EXPECT_NEAR(t1 / t32, 2.0, 1e-12);  // 32^(1/5) = 2
}

TEST(Material, HertzContactTimeHasUnitsOfTime)
{
    // Scaling R* by k with m* and E* fixed changes t by k^(-1/5) (a R*^2 form would give k^(-2/5)).
    const double t1 = hertz_contact_time(1e-5, 1e-3, 5e7, 1.0);
    const double t32 = hertz_contact_time(1e-5, 32e-3, 5e7, 1.0);
    EXPECT_NEAR(t1 / t32, 2.0, 1e-12);
    // Nondimensional check: m* = 1, E* sqrt(R*) = 3/4 with R* = 1, v = 1 gives 2.87 (16/9)^(1/5).
    EXPECT_NEAR(hertz_contact_time(1.0, 1.0, 0.75, 1.0), 2.87 * std::pow(16.0 / 9.0, 0.2), 1e-12);
}

TEST(Material, RestitutionBeta)
{
    EXPECT_DOUBLE_EQ(restitution_beta(1.0), 0.0);
    const double e = 0.6;
    EXPECT_NEAR(restitution_beta(e), std::log(e) / std::sqrt(std::log(e) * std::log(e) + M_PI * M_PI), 1e-15);
    EXPECT_LT(restitution_beta(0.3), restitution_beta(0.9));
}

}  // namespace
}  // namespace cratersim
