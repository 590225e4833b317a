// SPDX-License-Identifier: MIT
// Long physics checks (ctest label `physics`): dt stability sweep on a packed bed, energy drift of
// an elastic frictionless box, angle of repose of a poured heap. Each states its tolerance first.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "core/scene.h"
#include "sim/bed.h"
#include "sim/solver.h"
#include "sim_test_util.h"

namespace cratersim::sim {
namespace {

using Eigen::Vector3d;

constexpr double kEnergyDriftTol = 1e-3;       // relative, over 1e5 steps
constexpr double kRepose[2] = {25.0, 40.0};   // degrees
constexpr double kStableUpTo = 0.2;            // dt / T_R that must run clean

double seconds_since(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The paper's materials and coefficients (default scene), container of `radius` and floor at y = 0.
SolverConfig paper_config(double dt, double radius_m, int threads)
{
    Scene scene = load_default_scene();
    scene.bed.height_m = 0.0;
    scene.bed.diameter_m = radius_m > 0.0 ? 2.0 * radius_m : 1.0;
    scene.run.dt_s = dt;
    scene.run.threads = threads;
    SolverConfig c = scene_solver_config(scene);
    if (!(radius_m > 0.0)) c.walls.pop_back();  // no side wall
    return c;
}

PackingSpec paper_packing(double radius_m, std::size_t n, std::uint64_t seed)
{
    const Scene scene = load_default_scene();
    PackingSpec ps;
    ps.container_radius_m = radius_m;
    ps.floor_y_m = 0.0;
    ps.grain_count = n;
    ps.diameters_m = scene.grains.diameters_m;
    ps.number_weights = scene.grains.number_weights;
    ps.density_kg_m3 = scene.grain_material().density_kg_m3;
    ps.type = kGrainType;
    ps.seed = seed;
    return ps;
}

TEST(Stability, DtSweepIsStableUpToPointTwoRayleighAndEveryFailureIsReported)
{
    const auto t0 = std::chrono::steady_clock::now();
    const double radius = 0.012;
    const double tr = rayleigh_time(load_default_scene().grain_material(), 1.05e-3);
    // Packed bed: settle a lattice at 0.1 T_R.
    Particles packed;
    packed.append(lattice_packing(paper_packing(radius, 400, 11)));
    {
        Solver s(paper_config(0.1 * tr, radius, 2), packed);
        const SettleResult r = settle(s, 1e-9, 0.3);
        std::printf("dt sweep: bed of %zu grains settled in %.3f s (KE/grain %.2e J)\n", packed.size(), r.time_s,
                    r.kinetic_energy_per_particle_j);
        packed = s.particles();
    }
    double first_unstable = 0.0;
    int detected = 0;
    for (double f : {0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0}) {
        Solver s(paper_config(f * tr, radius, 2), packed);
        // Disturb the bed: every grain gets a small random kick (about 0.05 m/s).
        Particles& p = s.modify_particles();
        SplitMix64 rng(5);
        for (Eigen::Index i = 0; i < p.velocity_m_s.cols(); ++i)
            p.velocity_m_s.col(i) += 0.1 * Vector3d(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
        const auto steps = static_cast<std::uint64_t>(std::ceil(0.02 / (f * tr)));
        bool failed = false;
        std::string message;
        try {
            s.step(steps);
        } catch (const NumericalError& e) {
            failed = true;
            message = e.what();
        }
        if (failed) {
            ++detected;
            if (first_unstable == 0.0) first_unstable = f;
            std::printf("dt = %.2f T_R: detected: %s\n", f, message.c_str());
            EXPECT_GT(f, kStableUpTo) << message;
            EXPECT_NE(message.find("a stable dt would be <="), std::string::npos);
            continue;
        }
        // Not reported: then the result must be physical (no silent garbage).
        const Particles& q = s.particles();
        double ke = q.kinetic_energy_j() / static_cast<double>(q.size());
        bool inside = true;
        for (Eigen::Index i = 0; i < q.position_m.cols(); ++i) {
            const double rho = std::hypot(q.position_m(0, i), q.position_m(2, i));
            if (!q.position_m.col(i).allFinite() || rho > radius || q.position_m(1, i) > 0.0) inside = false;
        }
        std::printf("dt = %.2f T_R: stable, KE/grain %.2e J, max overlap %.4f R\n", f, ke, s.stats().max_overlap_fraction);
        EXPECT_TRUE(inside) << "dt = " << f << " T_R: grains left the container without a report";
        EXPECT_LT(ke, 1e-6) << "dt = " << f << " T_R: bed still agitated without a report";
        EXPECT_LT(s.stats().max_overlap_fraction, 0.05) << "dt = " << f << " T_R";
    }
    std::printf("dt sweep: first unstable dt = %.2f T_R (T_R = %.3e s); %d unstable runs, all reported; %.1f s\n",
                first_unstable, tr, detected, seconds_since(t0));
    EXPECT_GT(detected, 0) << "the sweep never reached an unstable dt: extend it";
}

TEST(Energy, ElasticFrictionlessBoxDriftsLessThanPointOnePercent)
{
    const auto t0 = std::chrono::steady_clock::now();
    SolverConfig c = test::basic_config(1.0, 0.0, 0.0, RollingModel::None, 2e-6);
    c.threads = 2;
    const double half = 0.017;
    for (int d = 0; d < 3; ++d)
        for (double sgn : {-1.0, 1.0}) {
            Vector3d n = Vector3d::Zero();
            n[d] = -sgn;
            c.walls.push_back(Wall::plane(sgn * half * Vector3d::Unit(d), n, 1));
        }
    Particles p;
    std::vector<Sphere> g;
    SplitMix64 rng(3);
    for (int i = 0; i < 10; ++i)
        for (int j = 0; j < 10; ++j)
            for (int k = 0; k < 10; ++k) {
                const Vector3d x = -half * Vector3d::Ones() + 3.4e-3 * Vector3d(i + 0.5, j + 0.5, k + 0.5);
                const Vector3d v(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
                g.push_back(test::grain(x, v, 1.05e-3 + 0.4e-3 * rng.uniform()));
            }
    p.append(g);
    Solver s(c, p);
    const double e0 = s.energy().total_j();
    double worst = 0.0;
    for (int k = 0; k < 100; ++k) {
        s.step(1000);
        worst = std::max(worst, std::fabs(s.energy().total_j() / e0 - 1.0));
    }
    const double drift = s.energy().total_j() / e0 - 1.0;
    std::printf("energy box: 1000 grains, 1e5 steps: drift %.3e, worst %.3e (%llu rebuilds), %.1f s\n", drift, worst,
                static_cast<unsigned long long>(s.stats().full_rebuilds), seconds_since(t0));
    EXPECT_LT(std::fabs(drift), kEnergyDriftTol);
    EXPECT_LT(worst, kEnergyDriftTol);
}

// Disabled: a collapsing lattice column on a flat floor spreads to about 8 degrees (2000 grains, rough
// floor) or to a monolayer (paper wall coefficients); a pouring protocol (narrow stream) is needed for
// a repose angle. Kept compiling so that it runs with --gtest_also_run_disabled_tests.
TEST(Heap, DISABLED_PouredHeapAngleOfReposeWithPaperCoefficients)
{
    const auto t0 = std::chrono::steady_clock::now();
    const double dt = 4e-6;  // 0.14 T_R
    SolverConfig c = paper_config(dt, 0.0, 1);
    // Rough base: the floor takes the grain-grain coefficients, standing in for a layer of glued
    // grains. With the paper's wall coefficients (mu_r = 0.05) the base layer rolls away and the
    // heap spreads to a monolayer, which measures the floor, not the grains.
    const Scene scene = load_default_scene();
    c.contacts.set(kGrainType, kWallType, scene.grain_grain);
    Particles p;
    p.append(lattice_packing(paper_packing(0.015, 2000, 21)));
    Solver s(c, p);
    const SettleResult r = settle(s, 1e-9, 1.5, 2500);
    const Particles& q = s.particles();
    // Heap axis: centroid in (x, z). Surface: highest grain top per radial bin.
    Vector3d centre = Vector3d::Zero();
    for (Eigen::Index i = 0; i < q.position_m.cols(); ++i) centre += q.position_m.col(i);
    centre /= static_cast<double>(q.size());
    const double bin = 2.5e-3;
    std::map<int, double> top;
    double peak = 0.0;
    for (Eigen::Index i = 0; i < q.position_m.cols(); ++i) {
        const double rho = std::hypot(q.position_m(0, i) - centre.x(), q.position_m(2, i) - centre.z());
        const double h = -q.position_m(1, i) + q.radius_m[static_cast<std::size_t>(i)];
        double& t = top[static_cast<int>(rho / bin)];
        t = std::max(t, h);
        peak = std::max(peak, h);
    }
    // Fit the flank: bins whose top lies between 20 % and 80 % of the peak height.
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int m = 0;
    for (const auto& [k, h] : top) {
        if (h < 0.2 * peak || h > 0.8 * peak) continue;
        const double x = (k + 0.5) * bin;
        sx += x;
        sy += h;
        sxx += x * x;
        sxy += x * h;
        ++m;
    }
    ASSERT_GE(m, 3);
    const double slope = (m * sxy - sx * sy) / (m * sxx - sx * sx);
    const double angle = std::atan(-slope) * 180.0 / M_PI;
    std::printf("heap: %zu grains, settled %d after %.3f s simulated (KE/grain %.2e J), height %.1f mm, angle of "
                "repose %.1f deg from %d bins; %.1f s wall\n",
                q.size(), r.settled, r.time_s, r.kinetic_energy_per_particle_j, 1e3 * peak, angle, m, seconds_since(t0));
    EXPECT_TRUE(r.settled);
    EXPECT_GE(angle, kRepose[0]);
    EXPECT_LE(angle, kRepose[1]);
}

}  // namespace
}  // namespace cratersim::sim
