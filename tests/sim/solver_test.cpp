// SPDX-License-Identifier: MIT
// Solver mechanics: history carried across neighbour-list rebuilds, bit-identical results for any
// thread count (race test), the projectile's own lists, blow-up reports, time-scale reports.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "sim/bed.h"
#include "sim/detail/distance_pass.h"
#include "sim/solver.h"
#include "sim/state_archive.h"
#include "sim_test_util.h"

namespace cratersim::sim {
namespace {

using Eigen::Vector3d;
using test::basic_config;
using test::grain;

/// A chain of n touching grains along x, inserted in reverse x order so that a re-sort permutes them.
Particles reversed_chain(int n)
{
    std::vector<Sphere> g;
    for (int k = n - 1; k >= 0; --k) g.push_back(grain({k * 2.4e-3, 0, 0}, Vector3d::Zero()));
    Particles p;
    p.append(g);
    return p;
}

TEST(NeighborLists, TangentialHistorySurvivesRebuildAndResort)
{
    Particles p = reversed_chain(6);
    NeighborLists lists;
    lists.init(p, {0.3e-3, 2.0}, 0, 6);
    lists.rebuild(p, {}, 1);
    ASSERT_EQ(lists.pair_j.size(), 5u);
    // History value of pair (i, j) as seen from i: id_i * 10 + id_j (antisymmetric by construction).
    auto value = [](std::uint32_t a, std::uint32_t b) { return static_cast<double>(a) * 10.0 + b - (b * 10.0 + a); };
    for (std::size_t i = 0; i < p.size(); ++i)
        for (std::uint32_t k = lists.pair_offsets[i]; k < lists.pair_offsets[i + 1]; ++k)
            for (int c = 0; c < 6; ++c)
                lists.pair_history[6 * k + c] = static_cast<PairHistory>(value(p.id[i], p.id[lists.pair_j[k]]));
    // Move everything (new grid), swap two grains' order by moving one, rebuild.
    for (Eigen::Index c = 0; c < p.position_m.cols(); ++c) p.position_m(0, c) = -p.position_m(0, c) + 1e-2;
    lists.rebuild(p, {}, 1);
    ASSERT_EQ(lists.pair_j.size(), 5u);
    for (std::size_t i = 0; i < p.size(); ++i)
        for (std::uint32_t k = lists.pair_offsets[i]; k < lists.pair_offsets[i + 1]; ++k)
            for (int c = 0; c < 6; ++c)
                EXPECT_EQ(lists.pair_history[6 * k + c], value(p.id[i], p.id[lists.pair_j[k]])) << i << " " << k;
    EXPECT_EQ(lists.stats().full_rebuilds, 2u);
}

TEST(NeighborLists, HistorySurvivesAddingParticles)
{
    Particles p = reversed_chain(4);
    NeighborLists lists;
    lists.init(p, {0.3e-3, 2.0}, 1, 6);
    const std::vector<Wall> walls{Wall::plane({0, 1.2e-3, 0}, -Vector3d::UnitY(), 1)};
    lists.rebuild(p, walls, 1);
    ASSERT_EQ(lists.pair_j.size(), 3u);
    ASSERT_EQ(lists.wall_index.size(), 4u);
    std::map<std::pair<std::uint32_t, std::uint32_t>, double> before;  // (row id, column id) -> first value
    for (std::size_t i = 0; i < p.size(); ++i) {
        for (std::uint32_t k = lists.pair_offsets[i]; k < lists.pair_offsets[i + 1]; ++k) {
            const double v = 10.0 * p.id[i] + p.id[lists.pair_j[k]];
            before[{p.id[i], p.id[lists.pair_j[k]]}] = v;
            for (int c = 0; c < 6; ++c) lists.pair_history[6 * k + c] = static_cast<PairHistory>(v + c);
        }
        for (std::uint32_t k = lists.wall_offsets[i]; k < lists.wall_offsets[i + 1]; ++k)
            lists.wall_history[6 * k] = 100.0 + p.id[i];
    }
    // Two grains added: one touching the chain's end, one far away. Re-init (the solver does this
    // when the count changes), rebuild: old contacts keep their history, new ones start at zero.
    p.append({grain({-2.4e-3, 0, 0}, Vector3d::Zero()), grain({0, 0, 0.05}, Vector3d::Zero())});
    lists.init(p, {0.3e-3, 2.0}, 1, 6);
    lists.rebuild(p, walls, 1);
    ASSERT_EQ(lists.pair_j.size(), 4u);
    int kept = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        for (std::uint32_t k = lists.pair_offsets[i]; k < lists.pair_offsets[i + 1]; ++k) {
            const std::uint32_t a = p.id[i], b = p.id[lists.pair_j[k]];
            const bool same = before.count({a, b}) > 0, swapped = before.count({b, a}) > 0;
            for (int c = 0; c < 6; ++c) {
                const double want = same ? before[{a, b}] + c : swapped ? -(before[{b, a}] + c) : 0.0;
                EXPECT_EQ(lists.pair_history[6 * k + c], want) << a << "-" << b;
            }
            kept += same || swapped;
        }
        for (std::uint32_t k = lists.wall_offsets[i]; k < lists.wall_offsets[i + 1]; ++k)
            EXPECT_EQ(lists.wall_history[6 * k], p.id[i] < 4 ? 100.0 + p.id[i] : 0.0);
    }
    EXPECT_EQ(kept, 3);
}

TEST(Solver, FixedParticleHoldsItsPlaceAndCarriesAGrain)
{
    SolverConfig c = basic_config(0.6, 0.5, 0.3, RollingModel::Epsd2, 5e-6);
    c.gravity_m_s2 = Vector3d(0, 9.81, 0);
    Sphere base = grain({0, 0, 0}, Vector3d::Zero());
    base.fixed = true;
    Particles p;
    p.append({base, grain({0, -2.6e-3, 0}, {0, 0.2, 0})});
    ASSERT_TRUE(p.fixed(0));
    ASSERT_FALSE(p.fixed(1));
    Solver s(c, p);
    s.step(40000);  // 0.2 s: the grain lands on the fixed one and comes to rest on top
    const Particles& q = s.particles();
    const std::size_t b = s.index_of(0), g = s.index_of(1);
    EXPECT_EQ(q.position_m.col(b), Vector3d::Zero());
    EXPECT_EQ(q.velocity_m_s.col(b), Vector3d::Zero());
    EXPECT_NEAR(q.position_m(1, g), -2.5e-3, 0.02e-3);  // on top, overlap from its weight only
    EXPECT_LT(q.velocity_m_s.col(g).norm(), 1e-4);
    EXPECT_GT(q.force_n(1, b), 0.0);  // the fixed grain feels the load but does not move
}

/// A small bed: 600 grains on a lattice in a 15 mm cylinder with its floor at y = 20 mm, under
/// gravity (+y down), and the solver's settings for it; `top`: its highest grain's y.
struct CylinderBed {
    SolverConfig config;
    Particles grains;
    double top = 1.0;
};
CylinderBed cylinder_bed(int threads, double dt)
{
    CylinderBed bed;
    SolverConfig& c = bed.config;
    c = basic_config(0.6, 0.5, 0.3, RollingModel::Epsd2, dt);
    c.gravity_m_s2 = Vector3d(0, 9.81, 0);
    c.threads = threads;
    c.parallel_min_particles = 0;  // exercise the threads even on this small bed
    c.walls.push_back(Wall::plane(Vector3d(0, 0.02, 0), -Vector3d::UnitY(), 1));
    c.walls.push_back(Wall::cylinder(Vector3d::Zero(), Vector3d::UnitY(), 0.015, 1));
    PackingSpec ps;
    ps.container_radius_m = 0.015;
    ps.floor_y_m = 0.02;
    ps.grain_count = 600;
    ps.diameters_m = {2.1e-3, 2.5e-3, 2.9e-3};
    ps.number_weights = {1, 4, 1};
    ps.density_kg_m3 = 2600;
    ps.type = 0;
    bed.grains.append(lattice_packing(ps));
    for (Eigen::Index i = 0; i < bed.grains.position_m.cols(); ++i)
        bed.top = std::min(bed.top, bed.grains.position_m(1, i));
    return bed;
}

/// A small bed in a cylinder with a projectile coming in.
Solver impact_solver(int threads, double dt = 2e-6)
{
    CylinderBed bed = cylinder_bed(threads, dt);
    // A 12 mm projectile (large: > 2x the median radius) at 2 m/s, with spin.
    bed.grains.add(Sphere{{0.002, bed.top - 0.0077, 0.001}, {0.3, 2.0, 0}, {0, 0, 50}, 0.006, 7865, 2});
    return Solver(bed.config, bed.grains);
}

TEST(Solver, BitIdenticalForAnyThreadCount)
{
    std::vector<Eigen::Matrix3Xd> x, w;
    for (int threads : {1, 2, 3, 2}) {
        Solver s = impact_solver(threads);
        s.step(600);
        const GrainField f = to_grain_field(s.particles(), {"grain", "wall", "projectile"}, s.time_s());
        x.push_back(f.position_m);
        w.push_back(f.angular_velocity_rad_s);
        EXPECT_GT(s.stats().large_rebuilds + s.stats().full_rebuilds, 1u);
    }
    for (std::size_t k = 1; k < x.size(); ++k) {
        EXPECT_EQ(std::memcmp(x[0].data(), x[k].data(), sizeof(double) * x[0].size()), 0) << "run " << k;
        EXPECT_EQ(std::memcmp(w[0].data(), w[k].data(), sizeof(double) * w[0].size()), 0) << "run " << k;
    }
}

// The AVX-512 distance pass (where the CPU has it) and the scalar one give the same run, bit for
// bit: the impact scene with rebuilds, the projectile's own lists and walls, at 1 and 3 threads.
TEST(Solver, VectorAndScalarDistancePassesGiveTheSameRun)
{
    if (detail::distance_pass_avx512() == nullptr) GTEST_SKIP() << "no AVX-512 on this CPU: one pass only";
    for (int threads : {1, 3}) {
        std::vector<Eigen::Matrix3Xd> x, v;
        for (const bool scalar : {false, true}) {
            SolverConfig c = impact_solver(threads).config();
            c.scalar_distance_pass = scalar;
            Solver s(c, impact_solver(threads).particles());
            s.step(600);
            x.push_back(s.particles().position_m);
            v.push_back(s.particles().angular_velocity_rad_s);
            EXPECT_GT(s.stats().full_rebuilds + s.stats().large_rebuilds, 1u);
        }
        EXPECT_EQ(std::memcmp(x[0].data(), x[1].data(), sizeof(double) * x[0].size()), 0) << threads << " threads";
        EXPECT_EQ(std::memcmp(v[0].data(), v[1].data(), sizeof(double) * v[0].size()), 0) << threads << " threads";
    }
}

TEST(Solver, ProjectileHasItsOwnListsAndFindsEveryContact)
{
    Solver s = impact_solver(2);
    const NeighborLists& L = s.neighbor_lists();
    ASSERT_EQ(L.large_count(), 1u);
    for (int round = 0; round < 6; ++round) {
        s.step(400);
        const Particles& p = s.particles();
        const std::size_t b = s.index_of(600);
        EXPECT_EQ(b, L.small_count());
        std::set<std::uint32_t> listed(L.large_j.begin(), L.large_j.end());
        int touching = 0;
        for (std::size_t j = 0; j < L.small_count(); ++j) {
            const double gap =
                (p.position_m.col(static_cast<Eigen::Index>(j)) - p.position_m.col(static_cast<Eigen::Index>(b)))
                    .norm() -
                p.radius_m[j] - p.radius_m[b];
            if (gap < 0) {
                ++touching;
                EXPECT_TRUE(listed.count(static_cast<std::uint32_t>(j))) << "missing contact with " << j;
            }
        }
        if (round == 5) {
            EXPECT_GT(touching, 0);
        }
    }
    EXPECT_GT(s.stats().large_rebuilds, 2u);
    // The projectile's radius did not set the grid: small-small lists stay short.
    EXPECT_LT(static_cast<double>(L.pair_j.size()) / static_cast<double>(L.small_count()), 12.0);
}

/// A cluster of four touching grains at rest and one grain flying from `x` at `v` (no gravity):
/// the fastest grain sets how often the lists must be rebuilt (the flying grain counted as any
/// other: `isolated` false), or its own clearance does while it is far from the others.
Solver fly_past(bool adaptive, const Vector3d& x, const Vector3d& v, bool isolated = false)
{
    SolverConfig c = basic_config(0.6, 0.5, 0.3, RollingModel::Epsd2, 2e-6);
    c.adaptive_skin = adaptive;
    c.isolated_grains = isolated;
    Particles p;
    p.append({grain({0, 0, 0}, Vector3d::Zero()), grain({2.5e-3, 0, 0}, Vector3d::Zero()),
              grain({0, 2.5e-3, 0}, Vector3d::Zero()), grain({0, 0, 2.5e-3}, Vector3d::Zero()), grain(x, v)});
    return Solver(c, p);
}

/// Two fly_past runs after the same steps: every grain's velocity the same to 1e-12 m/s, and `a`'s
/// momentum that of the flying grain at launch, `v` (equal grains, no gravity or walls).
void expect_same_collision(const Solver& a, const Solver& b, const Vector3d& v)
{
    for (std::uint32_t id = 0; id < 5; ++id) {
        const auto ia = static_cast<Eigen::Index>(a.index_of(id)), ib = static_cast<Eigen::Index>(b.index_of(id));
        EXPECT_NEAR((a.particles().velocity_m_s.col(ia) - b.particles().velocity_m_s.col(ib)).norm(), 0.0, 1e-12)
            << "grain " << id;
    }
    const Particles& q = a.particles();
    Vector3d momentum = Vector3d::Zero();
    for (std::size_t i = 0; i < q.size(); ++i) momentum += q.velocity_m_s.col(static_cast<Eigen::Index>(i));
    EXPECT_NEAR((momentum - v).norm(), 0.0, 1e-12);
}

TEST(Solver, TheSkinFollowsTheFastestGrainAndComesBackAtRest)
{
    // r_min 1.25 mm: the fixed skin is 0.25 mm; at 10 m/s and 2 us a step the grain moves 20 um, so a
    // fixed skin is rebuilt every 0.125 mm / 20 um ~ 6 steps, and the adaptive one grows to its
    // largest (1.25 mm, the 64 steps' travel capped), rebuilt every ~31 steps.
    const Vector3d x(-0.02, 0.01, 0), v(10, 0, 0);
    Solver fixed = fly_past(false, x, v), adaptive = fly_past(true, x, v);
    const double skin_min = 0.25e-3;
    EXPECT_DOUBLE_EQ(fixed.neighbor_lists().skin_m(), skin_min);
    EXPECT_DOUBLE_EQ(adaptive.neighbor_lists().skin_m(), skin_min);
    fixed.step(1000);
    adaptive.step(1000);
    EXPECT_DOUBLE_EQ(fixed.neighbor_lists().skin_m(), skin_min);
    EXPECT_DOUBLE_EQ(adaptive.neighbor_lists().skin_m(), 5.0 * skin_min);
    EXPECT_GT(fixed.stats().full_rebuilds, 1000u / 7);
    EXPECT_LT(adaptive.stats().full_rebuilds, 1000u / 25);
    // The grain stops: within 2 x 32 steps the skin is back at its smallest, by one rebuild.
    const std::uint64_t before = adaptive.stats().full_rebuilds;
    adaptive.kinematics().velocity_m_s.col(static_cast<Eigen::Index>(adaptive.index_of(4))).setZero();
    adaptive.step(100);
    EXPECT_DOUBLE_EQ(adaptive.neighbor_lists().skin_m(), skin_min);
    EXPECT_LE(adaptive.stats().full_rebuilds - before, 2u);
}

TEST(Solver, AnAdaptiveSkinFindsTheSameCollisionAndResumesBitForBit)
{
    // The flying grain hits the cluster head on (its centre line through grain 1): the same
    // outcome with the fixed skin and the adaptive one, whose lists hold more pairs.
    const Vector3d x(0.0125, 0, 0), v(-10, 0, 0);
    Solver fixed = fly_past(false, x, v), adaptive = fly_past(true, x, v);
    fixed.step(400);
    adaptive.step(400);  // the skin has grown and the grains touch
    EXPECT_GT(adaptive.neighbor_lists().skin_m(), fixed.neighbor_lists().skin_m());
    std::vector<std::byte> bytes;
    StateWriter w(bytes);
    adaptive.save_state(w);
    fixed.step(600);
    adaptive.step(600);
    expect_same_collision(adaptive, fixed, v);
    // A collision happened (the struck grain moves off).
    EXPECT_LT(adaptive.particles().velocity_m_s(0, static_cast<Eigen::Index>(adaptive.index_of(1))), -1.0);
    // Resumed from the saved state: the skin and the run as they were, bit for bit.
    Solver resumed = fly_past(true, x, Vector3d::Zero());
    StateReader r(bytes.data(), bytes.size(), "state");
    resumed.load_state(r);
    resumed.step(600);
    EXPECT_EQ(resumed.neighbor_lists().skin_m(), adaptive.neighbor_lists().skin_m());
    const Eigen::Matrix3Xd xa = adaptive.particles().position_m, xb = resumed.particles().position_m;
    EXPECT_EQ(std::memcmp(xa.data(), xb.data(), sizeof(double) * xa.size()), 0);
}

TEST(Solver, AnIsolatedGrainRebuildsByItsClearanceAndHitsTheSame)
{
    // The grain flies at 10 m/s (20 um a step) at the cluster, head on. Far from it, nothing lies
    // within the 5 x 5 x 5 cells around it: its clearance is 2 cells less two radii, 2 x 2.75 - 2 x
    // 1.25 = 3 mm at the first rebuild (skin 0.25 mm), then 2 x 3.75 - 2.5 = 5 mm once the skin has
    // grown for it to 1.25 mm, as without isolated grains. With its own travel counted twice (it is
    // also the fastest body) the lists last 75, then 125 steps, against 31 under the skin's half.
    // Near the cluster it is an ordinary grain again: the same collision, to round-off (the
    // particles' order at the rebuilds differs), and the same momentum.
    const Vector3d x(-0.02, 0, 0), v(10, 0, 0);
    Solver counted = fly_past(true, x, v, false), isolated = fly_past(true, x, v, true);
    const double skin_min = 0.25e-3;
    isolated.step(1);
    const NeighborLists& L = isolated.neighbor_lists();
    ASSERT_EQ(L.isolated_count(), 1u);
    EXPECT_NEAR(L.clearance()[isolated.index_of(4)], 3.0e-3, 1e-9);
    counted.step(700);
    isolated.step(699);
    // 700 steps of flight (14 mm; the gap was 17.5 mm): rebuilds at 75, then every 125 steps.
    EXPECT_DOUBLE_EQ(isolated.neighbor_lists().skin_m(), 5.0 * skin_min);
    EXPECT_DOUBLE_EQ(counted.neighbor_lists().skin_m(), 5.0 * skin_min);
    EXPECT_LE(isolated.stats().full_rebuilds, 8u);
    EXPECT_GE(counted.stats().full_rebuilds, 700u / 33);
    counted.step(800);
    isolated.step(800);
    expect_same_collision(isolated, counted, v);
    // It struck the cluster.
    EXPECT_LT(isolated.particles().velocity_m_s(0, static_cast<Eigen::Index>(isolated.index_of(4))), 5.0);
}

/// A bed of 600 grains in a cylinder and a spray of 21 grains flung down onto it from 20-30 mm above
/// its surface at 3-8 m/s on parallel paths 5 mm apart (ejecta falling back), under gravity: isolated
/// grains until they come near the bed (the fastest after about 1 900 steps, most within 3 000).
Solver spray(int threads, bool isolated)
{
    CylinderBed bed = cylinder_bed(threads, 2e-6);
    bed.config.isolated_grains = isolated;
    std::vector<Sphere> flung;
    for (int a = -2; a <= 2; ++a)
        for (int b = -2; b <= 2; ++b) {
            if (std::abs(a) == 2 && std::abs(b) == 2) continue;  // the corners: too near the wall
            const auto k = static_cast<double>(flung.size());
            const Vector3d at(0.005 * a, bed.top - 0.020 - 0.0005 * k, 0.005 * b);
            const Vector3d dir = Vector3d(-0.1, 1.0, -0.06).normalized();  // down, a little across: parallel paths
            flung.push_back(grain(at, (3.0 + 0.25 * k) * dir));
        }
    bed.grains.append(flung);
    return Solver(bed.config, bed.grains);
}

TEST(Solver, IsolatedGrainsMissNoContact)
{
    // At every step, every pair of grains that touch (brute force) is listed, and every grain that
    // touches a wall has that wall listed: the isolated grains' own bound misses nothing.
    Solver s = spray(2, true);
    std::size_t most_isolated = 0;
    int missing = 0, touching = 0;
    std::set<std::uint32_t> landed;  // flung grains (ids 600-620) that touched a grain or a wall
    for (int k = 0; k < 3000; ++k) {
        s.step(1);
        const NeighborLists& L = s.neighbor_lists();
        const Particles& p = s.particles();
        most_isolated = std::max(most_isolated, L.isolated_count());
        const auto listed = [&](std::size_t i, std::size_t j) {  // a row's columns ascend
            return std::binary_search(L.pair_j.begin() + L.pair_offsets[i], L.pair_j.begin() + L.pair_offsets[i + 1],
                                      static_cast<ParticleIndex>(j));
        };
        const double* x = p.position_m.data();
        for (std::size_t i = 0; i < L.small_count(); ++i) {
            for (std::size_t j = i + 1; j < L.small_count(); ++j) {
                const double reach = p.radius_m[i] + p.radius_m[j];
                const double dx = x[3 * i] - x[3 * j];
                if (dx >= reach || -dx >= reach) continue;
                const double dy = x[3 * i + 1] - x[3 * j + 1], dz = x[3 * i + 2] - x[3 * j + 2];
                if (dx * dx + dy * dy + dz * dz >= reach * reach) continue;
                ++touching;
                if (!listed(i, j)) ++missing;
                for (const std::size_t g : {i, j})
                    if (p.id[g] >= 600) landed.insert(p.id[g]);
            }
            for (std::size_t w = 0; w < s.config().walls.size(); ++w) {
                double en[3];
                if (s.config().walls[w].distance(x + 3 * i, en) >= p.radius_m[i]) continue;
                if (p.id[i] >= 600) landed.insert(p.id[i]);
                bool found = false;
                for (std::uint32_t q = L.wall_offsets[i]; q < L.wall_offsets[i + 1]; ++q)
                    found = found || L.wall_index[q] == w;
                if (!found) ++missing;
            }
        }
    }
    EXPECT_GE(most_isolated, 15u);  // most of the spray was isolated at some rebuild
    EXPECT_GE(landed.size(), 15u);  // and most of it came down among the others
    EXPECT_GT(touching, 10000);
    EXPECT_EQ(missing, 0);
}

TEST(Solver, IsolatedGrainsKeepTheRunBitIdenticalAndResumable)
{
    // In flight (1 200 steps), fewer rebuilds than with every grain under the skin's half: the
    // fastest (8 m/s, 16 um a step) sets the skin's half (about 0.5 mm) at ~32 steps; a clearance of
    // ~2.5 mm (the neighbours 5 mm apart) lasts ~78 steps with the fastest travel counted twice. For
    // any thread count the same bits, and a run saved while grains are isolated resumes bit for bit.
    Solver counted = spray(1, false);
    counted.step(1200);
    std::vector<Eigen::Matrix3Xd> x;
    std::uint64_t rebuilds = 0;
    for (int threads : {1, 2, 3}) {
        Solver s = spray(threads, true);
        s.step(1200);
        x.push_back(s.particles().position_m);
        rebuilds = s.stats().full_rebuilds;
    }
    for (std::size_t k = 1; k < x.size(); ++k)
        EXPECT_EQ(std::memcmp(x[0].data(), x[k].data(), sizeof(double) * x[0].size()), 0) << "run " << k;
    EXPECT_LT(static_cast<double>(rebuilds), 0.6 * static_cast<double>(counted.stats().full_rebuilds));
    Solver a = spray(2, true);
    a.step(200);
    ASSERT_GT(a.neighbor_lists().isolated_count(), 0u);
    std::vector<std::byte> bytes;
    StateWriter w(bytes);
    a.save_state(w);
    a.step(1000);
    Solver resumed = spray(1, true);
    StateReader r(bytes.data(), bytes.size(), "state");
    resumed.load_state(r);
    resumed.step(1000);
    EXPECT_EQ(std::memcmp(a.particles().position_m.data(), resumed.particles().position_m.data(),
                          sizeof(double) * a.particles().position_m.size()),
              0);
    EXPECT_EQ(std::memcmp(a.particles().position_m.data(), x[0].data(), sizeof(double) * x[0].size()), 0);
}

// The neighbour lists decide only which pairs are tested, never a force: the impact of a 12 mm
// projectile into the lattice bed gives the same run with the skin fixed at 0.05, 0.2 or 1 r_min
// (18x as many rebuilds at the smallest as at the largest) as with the adaptive skin. Only the
// sums' order moves with the rebuilds (round-off, grown by the collisions: 1e-12 m/s here); a
// contact history lost at a rebuild moves the projectile by 1e-2 m/s (the projectile's own list
// history zeroed at its rebuilds, tried). LIGGGHTS 3.8 fails this on the impact benchmark: its
// skin moves the projectile 0.7 % by 4 ms (sim/README.md, "Thread scaling").
TEST(Solver, TheImpactDoesNotDependOnTheNeighbourLists)
{
    const double r_min = 1.05e-3;  // cylinder_bed's smallest grain
    const Solver launch = impact_solver(1);
    std::vector<Vector3d> v, w;
    std::vector<std::uint64_t> rebuilds;
    for (const double skin_over_rmin : {0.0, 0.05, 0.2, 1.0}) {  // 0: the adaptive skin (the default)
        SolverConfig c = launch.config();
        c.adaptive_skin = skin_over_rmin == 0.0;
        if (!c.adaptive_skin) c.skin_m = skin_over_rmin * r_min;
        Solver s(c, launch.particles());
        s.step(1500);
        const auto b = static_cast<Eigen::Index>(s.index_of(600));
        v.push_back(s.particles().velocity_m_s.col(b));
        w.push_back(s.particles().angular_velocity_rad_s.col(b));
        rebuilds.push_back(s.stats().full_rebuilds + s.stats().large_rebuilds);
    }
    EXPECT_GT(rebuilds[1], 10 * rebuilds[3]);
    EXPECT_LT(v[0].norm(), 1.8);  // the projectile (2 m/s at launch) is in the bed, slowed
    for (std::size_t k = 1; k < v.size(); ++k) {
        EXPECT_LT((v[k] - v[0]).norm(), 1e-9) << "skin " << k;
        EXPECT_LT((w[k] - w[0]).norm(), 1e-6) << "skin " << k;  // of 41 rad/s
    }
}

TEST(Solver, BlowUpIsDetectedWithCauseAndStableDt)
{
    // A stiff grain-on-grain impact at a dt far beyond the contact time.
    Particles p;
    p.append({grain({-1.3e-3, 0, 0}, {5, 0, 0}), grain({1.3e-3, 0, 0}, {-5, 0, 0})});
    SolverConfig c = basic_config(0.9, 0.5, 0.0, RollingModel::None, 4e-5);
    c.stability.check_interval_steps = 1;
    Solver s(c, p);
    try {
        s.step(100);
        FAIL() << "no blow-up detected";
    } catch (const NumericalError& e) {
        const std::string msg = e.what();
        EXPECT_TRUE(msg.find("overlap") != std::string::npos || msg.find("energy grew") != std::string::npos) << msg;
        EXPECT_NE(msg.find("a stable dt would be <="), std::string::npos) << msg;
    }
}

TEST(Solver, APhysicalOverlapIsToldFromABlowUp)
{
    // Two sand grains (E = 1e8 Pa) meeting at 30 m/s: Hertz's overlap passes 0.3 of the radius
    // (about 0.38) at a resolved dt (2e-6 s = 0.07 T_R), energy lost, not gained. The run stops
    // saying so, without the dt advice that cannot help; at half the dt it stops the same way.
    // The two grains head on, at a dt and an overlap limit.
    const auto collision = [](double dt, double limit) {
        Particles p;
        p.append({grain({-1.3e-3, 0, 0}, {15, 0, 0}), grain({1.3e-3, 0, 0}, {-15, 0, 0})});
        SolverConfig c = basic_config(0.9, 0.5, 0.0, RollingModel::None, dt);
        c.stability.check_interval_steps = 1;
        c.stability.max_overlap_fraction = limit;
        return Solver(c, p);
    };
    for (const double dt : {2e-6, 1e-6}) {
        Solver s = collision(dt, 0.3);
        try {
            s.step(200);
            FAIL() << "the overlap passed the limit unnoticed";
        } catch (const NumericalError& e) {
            const std::string msg = e.what();
            EXPECT_NE(msg.find("not an integration failure"), std::string::npos) << msg;
            EXPECT_NE(msg.find("run.max_overlap_fraction"), std::string::npos) << msg;
            EXPECT_EQ(msg.find("a stable dt would be"), std::string::npos) << msg;
        }
    }
    // Under the limit raised to 0.5 the same collision runs through.
    Solver s = collision(2e-6, 0.5);
    EXPECT_NO_THROW(s.step(200));
    EXPECT_GT(s.stats().max_overlap_fraction, 0.3);
}

TEST(Solver, ReportsTimeScalesOfEveryPair)
{
    Solver s = impact_solver(1);
    std::set<std::string> pairs;
    for (const PairTimeScales& t : s.time_scales()) {
        pairs.insert(t.pair);
        EXPECT_GT(t.rayleigh_time_s, 0.0);
        EXPECT_GT(t.hertz_time_s, t.rayleigh_time_s);  // at these speeds contacts last longer than T_R
    }
    EXPECT_EQ(pairs, (std::set<std::string>{"grain-grain", "grain-projectile", "grain-wall", "projectile-wall"}));
    const double tr = std::min(rayleigh_time(test::kSand, 1.05e-3), rayleigh_time(test::kSteelProjectile, 0.006));
    EXPECT_DOUBLE_EQ(s.min_rayleigh_time_s(), tr);
    EXPECT_NE(s.time_scales_report().to_json().find("grain-grain"), std::string::npos);
}

TEST(Particles, GrainFieldRoundTrip)
{
    Solver s = impact_solver(1);
    s.step(10);
    const GrainField f = to_grain_field(s.particles(), {"grain", "wall", "projectile"}, s.time_s());
    ASSERT_EQ(f.size(), 601u);
    EXPECT_EQ(f.material_names, (std::vector<std::string>{"grain", "projectile"}));
    const Particles back = from_grain_field(f, {2600.0, 7865.0}, {0, 2});
    const GrainField f2 = to_grain_field(back, {"grain", "wall", "projectile"}, s.time_s());
    EXPECT_TRUE(f == f2);
}

}  // namespace
}  // namespace cratersim::sim
