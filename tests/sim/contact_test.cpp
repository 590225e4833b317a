// SPDX-License-Identifier: MIT
// The contact law against analytic results: restitution and Hertz duration of head-on and wall
// collisions, sliding to rolling, rolling resistance (CDT, EPSD2), momentum conservation.
// Each test states its tolerance up front.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "sim/bed.h"
#include "sim/solver.h"
#include "sim_test_util.h"

namespace cratersim::sim {
namespace {

using Eigen::Vector3d;
using test::basic_config;
using test::grain;

constexpr double kRestitutionTol = 0.01;  // relative
constexpr double kDurationTol = 0.02;  // relative, against 2.87 (m*^2 / (R* E*^2 v))^(1/5)
constexpr double kRollingTol = 0.01;  // relative: 5/7 v0 and the sliding distance
constexpr double kCdtTol = 0.02;  // relative: deceleration 5/7 mu_r g
constexpr double kG = 9.81;

struct Collision {
    double restitution = 0.0;
    double duration_s = 0.0;
    double max_overlap_m = 0.0;
};

/// `normal`, `v_char`: the normal law (Hooke's characteristic velocity).
Collision head_on(double e, double v, NormalModel normal = NormalModel::Hertz, double v_char = 0.0)
{
    const double r = 1.25e-3, dt = 2.5e-7;
    Particles p;
    p.append({grain({-r - 1e-5, 0, 0}, {0.5 * v, 0, 0}), grain({r + 1e-5, 0, 0}, {-0.5 * v, 0, 0})});
    Solver s(basic_config(e, 0.5, 0.0, RollingModel::None, dt, normal, v_char), p);
    int in_contact = 0;
    double max_overlap = 0.0;
    for (int k = 0; k < 100000; ++k) {
        s.step();
        const auto& q = s.particles();
        const double gap = (q.position_m.col(s.index_of(1)) - q.position_m.col(s.index_of(0))).norm() - 2 * r;
        if (gap < 0) ++in_contact;
        max_overlap = std::max(max_overlap, -gap);
        if (in_contact > 0 && gap > 1e-6) break;
    }
    const auto& q = s.particles();
    const double vrel = q.velocity_m_s(0, s.index_of(1)) - q.velocity_m_s(0, s.index_of(0));
    return {vrel / v, in_contact * dt, max_overlap};
}

TEST(Contact, HeadOnRestitutionMatchesInput)
{
    for (double e : {0.3, 0.6, 0.9}) {
        const Collision c = head_on(e, 1.0);
        std::printf("head-on e = %.2f: measured %.5f (%.3f %%)\n", e, c.restitution, 100 * (c.restitution / e - 1));
        EXPECT_NEAR(c.restitution, e, kRestitutionTol * e) << "e = " << e;
    }
}

TEST(Contact, ElasticHeadOnDurationIsHertzian)
{
    const double v = 1.0, r = 1.25e-3;
    const double m = test::kSand.density_kg_m3 * 4.0 / 3.0 * M_PI * r * r * r;
    const double hertz = hertz_contact_time(0.5 * m, 0.5 * r, effective_youngs_modulus(test::kSand, test::kSand), v);
    for (double e : {0.99, 1.0}) {
        const Collision c = head_on(e, v);
        std::printf("head-on e = %.2f: duration %.4e s, Hertz %.4e s (%.3f %%); restitution %.5f\n", e, c.duration_s,
                    hertz, 100 * (c.duration_s / hertz - 1), c.restitution);
        EXPECT_NEAR(c.duration_s, hertz, kDurationTol * hertz);
        EXPECT_NEAR(c.restitution, e, kRestitutionTol * e);
    }
}

TEST(Contact, ElasticHeadOnMaxOverlapIsHertzian)
{
    // The impact run's blow-up limit rests on this: (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), within 1 %,
    // from a gentle 1 m/s to the 20 m/s of grains struck by a fast spinning projectile.
    const double r = 1.25e-3;
    const double m = test::kSand.density_kg_m3 * 4.0 / 3.0 * M_PI * r * r * r;
    for (double v : {1.0, 20.0}) {
        const double hertz = hertz_max_overlap(0.5 * m, 0.5 * r, effective_youngs_modulus(test::kSand, test::kSand), v);
        const Collision c = head_on(1.0, v);
        std::printf("head-on at %.0f m/s: max overlap %.4e m, Hertz %.4e m (%.3f %%), %.3f of the radius\n", v,
                    c.max_overlap_m, hertz, 100 * (c.max_overlap_m / hertz - 1), c.max_overlap_m / r);
        EXPECT_NEAR(c.max_overlap_m, hertz, 0.01 * hertz) << v << " m/s";
    }
}

// The Hooke law (LIGGGHTS model hooke): a damped linear oscillator, so the restitution is the input
// exactly and the contact lasts half a damped period, pi / sqrt(kn / m* - (gamma_n / 2 m*)^2), with
// kn = 16/15 sqrt(R*) E* (15 m* V^2 / (16 sqrt(R*) E*))^(1/5) and gamma_n = sqrt(4 m* kn / (1 + (pi / ln e)^2)).
// Its stiffness is set so that at the characteristic velocity V the largest overlap is Hertz's.
double hooke_kn(double meff, double reff, double youngs_eff, double v_char)
{
    return 16.0 / 15.0 * std::sqrt(reff) * youngs_eff *
           std::pow(15.0 * meff * v_char * v_char / (16.0 * std::sqrt(reff) * youngs_eff), 0.2);
}

TEST(Contact, HookeHeadOnRestitutionMatchesInput)
{
    for (double e : {0.3, 0.6, 0.9}) {
        const Collision c = head_on(e, 1.0, NormalModel::Hooke, 1.0);
        std::printf("Hooke head-on e = %.2f: measured %.5f (%.3f %%)\n", e, c.restitution,
                    100 * (c.restitution / e - 1));
        EXPECT_NEAR(c.restitution, e, kRestitutionTol * e) << "e = " << e;
    }
}

TEST(Contact, HookeHeadOnDurationIsHalfTheDampedPeriod)
{
    const double r = 1.25e-3;
    const double meff = 0.5 * test::kSand.density_kg_m3 * 4.0 / 3.0 * M_PI * r * r * r;
    const double kn = hooke_kn(meff, 0.5 * r, effective_youngs_modulus(test::kSand, test::kSand), 1.0);
    for (double e : {0.5, 0.9, 1.0}) {
        const double log_e = std::log(e);
        const double gamma = std::sqrt(4.0 * meff * kn * log_e * log_e / (log_e * log_e + M_PI * M_PI));
        const double expected = M_PI / std::sqrt(kn / meff - gamma * gamma / (4.0 * meff * meff));
        // The duration does not depend on the impact speed (a linear spring).
        for (double v : {0.5, 2.0}) {
            const Collision c = head_on(e, v, NormalModel::Hooke, 1.0);
            std::printf("Hooke head-on e = %.2f at %.1f m/s: duration %.4e s, expected %.4e s (%.3f %%)\n", e, v,
                        c.duration_s, expected, 100 * (c.duration_s / expected - 1));
            EXPECT_NEAR(c.duration_s, expected, kDurationTol * expected) << "e = " << e << ", v = " << v;
        }
    }
}

TEST(Contact, HookeMaxOverlapAtItsCharacteristicVelocityIsHertzian)
{
    const double r = 1.25e-3;
    const double m = test::kSand.density_kg_m3 * 4.0 / 3.0 * M_PI * r * r * r;
    // (At 2V = 40 m/s the overlap would pass the solver's blow-up limit, 0.3 of the radius.)
    for (double v : {1.0, 5.0}) {
        const double hertz = hertz_max_overlap(0.5 * m, 0.5 * r, effective_youngs_modulus(test::kSand, test::kSand), v);
        const Collision c = head_on(1.0, v, NormalModel::Hooke, v);
        std::printf("Hooke head-on at V = %.0f m/s: max overlap %.4e m, Hertz %.4e m (%.3f %%)\n", v, c.max_overlap_m,
                    hertz, 100 * (c.max_overlap_m / hertz - 1));
        EXPECT_NEAR(c.max_overlap_m, hertz, 0.01 * hertz) << v << " m/s";
        // Twice as fast as V: the linear spring overlaps twice as far (Hertz: 2^(4/5)).
        const Collision fast = head_on(1.0, 2.0 * v, NormalModel::Hooke, v);
        EXPECT_NEAR(fast.max_overlap_m, 2.0 * hertz, 0.02 * hertz) << v << " m/s";
    }
}

TEST(Contact, DropOnBottomWallRestitutionUsesWallMaterial)
{
    const double r = 1.25e-3, dt = 2.5e-7;
    for (const NormalModel normal : {NormalModel::Hertz, NormalModel::Hooke})
        for (double e : {0.3, 0.6, 0.9}) {
            SolverConfig c = basic_config(e, 0.5, 0.0, RollingModel::None, dt, normal, 1.0);
            c.gravity_m_s2 = Vector3d(0, kG, 0);
            c.walls.push_back(Wall::plane(Vector3d::Zero(), -Vector3d::UnitY(), 1));
            Particles p;
            p.append({grain({0, -r - 1e-5, 0}, {0, 1.0, 0})});
            Solver s(c, p);
            double v_in = 0.0, v_out = 0.0;
            bool touched = false;
            for (int k = 0; k < 100000; ++k) {
                const double v_before = s.particles().velocity_m_s(1, 0);
                s.step();
                const double y = s.particles().position_m(1, 0);
                if (!touched && y > -r) {
                    touched = true;
                    v_in = v_before;
                }
                if (touched && y < -r) {
                    v_out = -s.particles().velocity_m_s(1, 0);
                    break;
                }
            }
            std::printf("wall drop (%s) e = %.2f: measured %.5f\n", to_string(normal).c_str(), e, v_out / v_in);
            EXPECT_NEAR(v_out / v_in, e, kRestitutionTol * e) << to_string(normal);
        }
}

/// A sphere resting on the floor (y = 0, normal -y) at its equilibrium overlap.
Solver on_floor(double mu, double mu_r, RollingModel model, double v0, double w0, double e = 0.6)
{
    const double r = 1.25e-3;
    SolverConfig c = basic_config(e, mu, mu_r, model, 1e-6);
    c.gravity_m_s2 = Vector3d(0, kG, 0);
    c.walls.push_back(Wall::plane(Vector3d::Zero(), -Vector3d::UnitY(), 1));
    const double m = test::kSand.density_kg_m3 * 4.0 / 3.0 * M_PI * r * r * r;
    const double es = effective_youngs_modulus(test::kSand, test::kSteelWall);
    const double delta = std::pow(m * kG / (4.0 / 3.0 * es * std::sqrt(r)), 2.0 / 3.0);
    Particles p;
    p.append({grain({0, -(r - delta), 0}, {v0, 0, 0}, r, {0, 0, w0})});
    return Solver(c, p);
}

TEST(Contact, SlidingSphereReachesPureRollingAtFiveSevenths)
{
    const double v0 = 0.5, mu = 0.5, r = 1.25e-3;
    Solver s = on_floor(mu, 0.0, RollingModel::None, v0, 0.0);
    double x_roll = 0.0, v_roll = 0.0;
    for (int k = 0; k < 1000000; ++k) {
        s.step();
        const auto& q = s.particles();
        const double cr = 0.5 * (r - q.position_m(1, 0));  // r - deltan / 2, deltan = r + y
        if (q.velocity_m_s(0, 0) - q.angular_velocity_rad_s(2, 0) * cr <= 0.0) {
            x_roll = q.position_m(0, 0);
            v_roll = q.velocity_m_s(0, 0);
            break;
        }
    }
    // After the switch the sphere keeps rolling at that speed (no rolling resistance).
    s.step(5000);
    const double v_later = s.particles().velocity_m_s(0, 0);
    const double x_expected = 12.0 * v0 * v0 / (49.0 * mu * kG);
    std::printf("sliding: v_roll/v0 = %.5f (5/7 = %.5f), later %.5f; distance %.5e m (analytic %.5e, %.3f %%)\n",
                v_roll / v0, 5.0 / 7.0, v_later / v0, x_roll, x_expected, 100 * (x_roll / x_expected - 1));
    EXPECT_NEAR(v_roll, 5.0 / 7.0 * v0, kRollingTol * 5.0 / 7.0 * v0);
    EXPECT_NEAR(v_later, 5.0 / 7.0 * v0, kRollingTol * 5.0 / 7.0 * v0);
    EXPECT_NEAR(x_roll, x_expected, kRollingTol * x_expected);
}

TEST(Contact, CdtRollingDeceleratesAtAnalyticRate)
{
    const double v0 = 0.2, mu_r = 0.05, r = 1.25e-3;
    Solver s = on_floor(0.5, mu_r, RollingModel::Cdt, v0, v0 / r);
    s.step(10000);  // 0.01 s
    const double t1 = s.time_s(), v1 = s.particles().velocity_m_s(0, 0);
    s.step(200000);  // 0.2 s more
    const double t2 = s.time_s(), v2 = s.particles().velocity_m_s(0, 0);
    const double a = (v2 - v1) / (t2 - t1);
    const double expected = -5.0 / 7.0 * mu_r * kG;
    std::printf("CDT: deceleration %.5f m/s^2, analytic %.5f (%.3f %%)\n", a, expected, 100 * (a / expected - 1));
    EXPECT_NEAR(a, expected, kCdtTol * std::fabs(expected));
}

TEST(Contact, Epsd2RollingComesToRestWithoutCreep)
{
    const double v0 = 0.2, mu_r = 0.05, r = 1.25e-3;
    Solver s = on_floor(0.5, mu_r, RollingModel::Epsd2, v0, v0 / r);
    s.step(700000);  // 0.7 s: v0 / (5/7 mu_r g) = 0.57 s
    const double x1 = s.particles().position_m(0, 0);
    const double v1 = s.particles().velocity_m_s(0, 0);
    s.step(300000);
    const double x2 = s.particles().position_m(0, 0);
    const double v2 = s.particles().velocity_m_s(0, 0);
    std::printf("EPSD2: v at 0.7 s %.3e m/s, at 1.0 s %.3e m/s; drift over 0.3 s %.3e m (stopped at x = %.4f m)\n", v1,
                v2, x2 - x1, x2);
    EXPECT_LT(std::fabs(v1), 1e-4);
    EXPECT_LT(std::fabs(v2), 1e-4);
    EXPECT_LT(std::fabs(x2 - x1), 1e-6);  // 1 um over 0.3 s: no creep
    EXPECT_GT(x2, 0.5 * v0 * v0 / (5.0 / 7.0 * mu_r * kG) * 0.5);  // it did roll first
}

TEST(Contact, MomentumIsConservedInGrainCollisions)
{
    SolverConfig c = basic_config(0.6, 0.5, 0.3, RollingModel::Epsd2, 1e-6);
    Particles p;
    SplitMix64 rng(7);
    std::vector<Sphere> g;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            for (int k = 0; k < 4; ++k) {
                const Vector3d x(i * 2.7e-3, j * 2.7e-3, k * 2.7e-3);
                const Vector3d v = -0.5 * (x - Vector3d::Constant(4.05e-3)) / 4e-3 +
                                   0.1 * Vector3d(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
                g.push_back(grain(x, v, 1.05e-3 + 0.2e-3 * rng.uniform(), 100 * Vector3d(rng.uniform(), 0, 0)));
            }
    p.append(g);
    auto momentum = [](const Particles& q, double& scale) {
        Vector3d sum = Vector3d::Zero();
        scale = 0.0;
        for (std::size_t i = 0; i < q.size(); ++i) {
            sum += q.mass_kg[i] * q.velocity_m_s.col(static_cast<Eigen::Index>(i));
            scale += q.mass_kg[i] * q.velocity_m_s.col(static_cast<Eigen::Index>(i)).norm();
        }
        return sum;
    };
    double scale = 0.0;
    const Vector3d p0 = momentum(p, scale);
    Solver s(c, p);
    s.step(5000);
    double scale1 = 0.0;
    const Vector3d p1 = momentum(s.particles(), scale1);
    std::printf("momentum: |dP| / sum m|v| = %.3e over 5000 steps, %llu rebuilds\n", (p1 - p0).norm() / scale,
                static_cast<unsigned long long>(s.stats().full_rebuilds));
    EXPECT_LT((p1 - p0).norm(), 1e-13 * scale);
    EXPECT_GT(s.stats().full_rebuilds, 1u);
}

}  // namespace
}  // namespace cratersim::sim
