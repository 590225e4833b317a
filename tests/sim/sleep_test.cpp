// SPDX-License-Identifier: MIT
// Sleeping grains: a settled bed falls asleep and then costs nothing, a disturbance wakes the
// region around it and the bed falls asleep again, contact history survives sleep and wake, a
// collision with a sleeping grain is the collision with a resting one (momentum), and the
// properties of the solver hold: bit-identical results for any thread count, a saved state that
// continues bit for bit.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <utility>

#include <gtest/gtest.h>

#include "sim/bed.h"
#include "sim/detail/contact_law.h"
#include "sim/solver.h"
#include "sim/state_archive.h"
#include "sim_test_util.h"
#include "tests/support/test_support.h"

namespace cratersim::sim {
namespace {

using Eigen::Vector3d;
using test::basic_config;
using test::grain;

constexpr double kDt = 5e-6;

SleepSettings sleep_settings()
{
    SleepSettings z;
    z.enabled = true;
    z.speed_m_s = 0.02;
    z.hold_s = 0.005;
    z.wake_speed_m_s = 2.0 * z.speed_m_s;  // the defaults' factors (datasets/defaults/paper.toml)
    z.wake_force_fraction = 5.0;
    z.wake_shell_m = 0.0;
    return z;
}

/// The container of the beds below: a floor at y = 12 mm (y down) and a 12 mm cylinder.
SolverConfig bed_config(bool sleeping, int threads = 1)
{
    SolverConfig c = basic_config(0.6, 0.5, 0.3, RollingModel::Epsd2, kDt);
    c.gravity_m_s2 = Vector3d(0, 9.81, 0);
    c.threads = threads;
    c.parallel_min_particles = 0;  // threads even on a small bed
    c.walls.push_back(Wall::plane(Vector3d(0, 0.012, 0), -Vector3d::UnitY(), 1));
    c.walls.push_back(Wall::cylinder(Vector3d::Zero(), Vector3d::UnitY(), 0.012, 1));
    if (sleeping) c.sleep = sleep_settings();
    return c;
}

/// A settled bed of 500 grains (the same one for every test: settled once, without sleeping, per
/// build of this binary: the tests below run in processes of their own, and settling it is most of
/// what they cost, a minute each under the sanitizers).
const Particles& settled_bed()
{
    static const Particles bed = [] {
        const std::vector<std::byte> bytes = cratersim::testing::cached_bytes("sleep_test_settled_bed.state", [] {
            PackingSpec ps{0.012, 0.012, 500, {2.1e-3, 2.5e-3, 2.9e-3}, {1, 4, 1}, 2600, 0, 5, 1.02};
            Particles p;
            p.append(lattice_packing(ps));
            Solver s(bed_config(false), p);
            settle(s, 1e-11, 1.0);
            s.step(4000);
            std::vector<std::byte> out;
            StateWriter w(out);
            Particles settled = s.particles();
            settled.serialize(w);
            return out;
        });
        Particles p;
        StateReader r(bytes.data(), bytes.size(), "settled bed (test cache)");
        p.serialize(r);
        return p;
    }();
    return bed;
}

/// Grain contacts with history, by (lower id, higher id), the history seen from the lower id.
std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<double>> histories(const Solver& s)
{
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<double>> out;
    const NeighborLists& L = s.neighbor_lists();
    const Particles& p = s.particles();
    const int w = L.history_width();
    for (std::size_t i = 0; i < L.active_count(); ++i)
        for (std::uint32_t k = L.pair_offsets[i]; k < L.pair_offsets[i + 1]; ++k) {
            const PairHistory* h = L.pair_history.data() + static_cast<std::size_t>(w) * k;
            bool any = false;
            for (int q = 0; q < w; ++q) any = any || h[q] != 0.0;
            if (!any) continue;
            std::uint32_t a = p.id[i], b = p.id[L.pair_j[k]];
            const double sign = a < b ? 1.0 : -1.0;
            if (a > b) std::swap(a, b);
            std::vector<double>& v = out[{a, b}];
            for (int q = 0; q < w; ++q) v.push_back(sign * h[q]);
        }
    return out;
}

void set_all_asleep(Solver& s, std::uint8_t asleep)
{
    Particles& p = s.modify_particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
        p.asleep[i] = asleep;
        p.quiet_steps[i] = 0;
    }
}

TEST(Sleep, SettledBedFallsAsleepAndThenCostsNothing)
{
    Solver s(bed_config(true), settled_bed());
    ASSERT_EQ(s.awake_grains(), 500u);
    s.step(static_cast<std::uint64_t>(0.05 / kDt));  // 10 hold times
    EXPECT_EQ(s.awake_grains(), 0u);
    // Nothing is listed, nothing integrated: no rebuild, not a bit moves.
    EXPECT_EQ(s.neighbor_lists().active_count(), 0u);
    EXPECT_EQ(s.neighbor_lists().pair_j.size(), 0u);
    EXPECT_GT(s.neighbor_lists().frozen_contact_count(), 400u);  // the bed's contacts, kept by id
    const Eigen::Matrix3Xd x = s.particles().position_m;
    const auto rebuilds = s.stats().full_rebuilds;
    s.step(2000);
    EXPECT_EQ(s.stats().full_rebuilds, rebuilds);
    EXPECT_EQ(std::memcmp(x.data(), s.particles().position_m.data(), sizeof(double) * x.size()), 0);
    EXPECT_EQ(s.particles().velocity_m_s.norm(), 0.0);
}

/// A grain dropped at 0.5 m/s onto the surface of the settled bed, 4 mm off the axis.
Particles with_dropped_grain(Particles p, Vector3d& drop)
{
    double top = 1.0;
    for (Eigen::Index i = 0; i < p.position_m.cols(); ++i) top = std::min(top, p.position_m(1, i));
    drop = Vector3d(0.004, top - 4e-3, 0.0);
    p.append({grain(drop, {0, 0.5, 0})});
    return p;
}

/// From now on, every step adds the bed grains (ids below 500) awake then to `woke`.
void record_woken_bed_grains(Solver& s, std::set<std::uint32_t>& woke)
{
    s.on_step([&woke](Solver& sv) {
        const Particles& p = sv.particles();
        for (std::size_t i = 0; i < sv.neighbor_lists().active_count(); ++i)
            if (!p.asleep[i] && p.id[i] < 500) woke.insert(p.id[i]);
    });
}

TEST(Sleep, DroppedGrainWakesTheRegionItDisturbsAndTheBedSleepsAgain)
{
    // The reference: the same drop on the bed without sleeping (every grain awake, at rest). The
    // grains it sets moving, and how far from the drop point they lie.
    Particles still = settled_bed();
    for (Eigen::Index i = 0; i < still.velocity_m_s.cols(); ++i) {
        still.velocity_m_s.col(i).setZero();
        still.angular_velocity_rad_s.col(i).setZero();
    }
    Vector3d drop;
    std::vector<double> vmax(500, 0.0);
    {
        Solver s(bed_config(false), with_dropped_grain(still, drop));
        s.on_step([&](Solver& sv) {
            const Particles& p = sv.particles();
            for (std::size_t i = 0; i < p.size(); ++i)
                if (p.id[i] < 500)
                    vmax[p.id[i]] = std::max(vmax[p.id[i]], p.velocity_m_s.col(static_cast<Eigen::Index>(i)).norm());
        });
        s.step(static_cast<std::uint64_t>(0.02 / kDt));
    }
    const GrainField bed = to_grain_field(settled_bed(), {"grain"}, 0.0);
    auto distance = [&](std::uint32_t id) { return (Vector3d(bed.position_m.col(id)) - drop).norm(); };
    const SleepSettings z = sleep_settings();
    double reach = 0.0;  // the farthest grain the drop set moving faster than half the wake speed
    std::size_t disturbed = 0;
    for (std::uint32_t id = 0; id < 500; ++id)
        if (vmax[id] > 0.5 * z.speed_m_s) {
            reach = std::max(reach, distance(id));
            ++disturbed;
        }
    ASSERT_GT(disturbed, 5u);
    // With sleeping: the bed asleep, the same drop.
    Solver s(bed_config(true), settled_bed());
    s.sleep_quiet_grains();
    s.step(static_cast<std::uint64_t>(0.05 / kDt));
    ASSERT_EQ(s.awake_grains(), 0u);
    s.modify_particles().append({grain(drop, {0, 0.5, 0})});
    std::set<std::uint32_t> woke;
    record_woken_bed_grains(s, woke);
    s.step(static_cast<std::uint64_t>(0.02 / kDt));
    // Every grain the drop really moved (faster than 5 x the sleep speed) woke...
    for (std::uint32_t id = 0; id < 500; ++id)
        if (vmax[id] > 5.0 * z.speed_m_s) {
            EXPECT_TRUE(woke.count(id)) << "grain " << id << " moved at " << vmax[id] << " m/s";
        }
    // ...and the woken ones lie within the disturbed region (plus a grain diameter).
    EXPECT_LT(woke.size(), 250u);  // not the whole bed
    for (const std::uint32_t id : woke)
        EXPECT_LT(distance(id), reach + 2.9e-3) << "grain " << id << " woke far from the drop";
    s.on_step(nullptr);
    s.step(static_cast<std::uint64_t>(0.15 / kDt));
    EXPECT_EQ(s.awake_grains(), 0u);  // all asleep again, the dropped grain too
    EXPECT_TRUE(s.particles().asleep[s.index_of(500)]);
}

/// A grain between two fixed grains, pressed by both (1 um overlap each side) and pushed along the
/// line at 0.01 m/s: it rattles in place (a Hertz oscillation: period ~0.4 ms, amplitude ~0.6 um,
/// nearly undamped). And, far from them, a free grain creeping at half that speed.
Particles rattler_and_creeper()
{
    const double r = 1.25e-3, gap = 2.0 * r - 1e-6;
    Sphere left = grain({-gap, 0, 0}, {0, 0, 0}, r), right = grain({gap, 0, 0}, {0, 0, 0}, r);
    left.fixed = right.fixed = true;
    Particles p;
    p.append({left, grain({0, 0, 0}, {0.01, 0, 0}, r), right, grain({0, 0.02, 0}, {0.005, 0, 0}, r)});
    return p;
}

TEST(Sleep, DriftLimitLetsAGrainShakenInPlaceSleepButNotOneThatCreeps)
{
    SolverConfig c = basic_config(0.99, 0.5, 0.3, RollingModel::Epsd2, 1e-6);
    c.sleep = sleep_settings();  // both grains are below its sleep speed (0.02 m/s)
    c.sleep.hold_s = 2e-3;  // five periods of the rattle
    c.sleep.wake = false;  // the question here is only who falls asleep
    const std::uint64_t steps = 20000;  // ten hold times
    const auto asleep = [](const Solver& s, std::uint32_t id) {
        const Particles& q = s.particles();
        for (std::size_t i = 0; i < q.size(); ++i)
            if (q.id[i] == id) return q.asleep[i] != 0;
        ADD_FAILURE() << "no particle with id " << id;
        return false;
    };
    {  // The speed alone: both sleep.
        Solver s(c, rattler_and_creeper());
        s.step(steps);
        EXPECT_TRUE(asleep(s, 1));
        EXPECT_TRUE(asleep(s, 3));
    }
    {  // Within 2 um of where the quiet began: the rattler (1.2 um end to end) sleeps; the creeper
        // (10 um per hold time) never stays within it long enough.
        c.sleep.drift_m = 2e-6;
        Solver s(c, rattler_and_creeper());
        s.step(steps);
        EXPECT_TRUE(asleep(s, 1));
        EXPECT_FALSE(asleep(s, 3));
    }
}

TEST(Sleep, WithWakingOffSleepersAreFixedBodies)
{
    // The same drop on the sleeping bed, sleepers pinned (SleepSettings::wake = false, a tiled
    // bed's interior): not one bed grain moves, the dropped grain rests on them and falls asleep.
    SolverConfig c = bed_config(true);
    c.sleep.wake = false;
    Solver s(c, settled_bed());
    s.sleep_quiet_grains();
    s.step(static_cast<std::uint64_t>(0.05 / kDt));
    ASSERT_EQ(s.awake_grains(), 0u);
    std::vector<Vector3d> before(500);
    for (std::uint32_t id = 0; id < 500; ++id)
        before[id] = s.particles().position_m.col(static_cast<Eigen::Index>(s.index_of(id)));
    Vector3d drop;
    with_dropped_grain(s.particles(), drop);  // where to drop it (4 mm above the highest grain)
    s.modify_particles().append({grain(drop, {0, 0.5, 0})});
    std::size_t most_awake = 0;
    s.on_step([&](Solver& sv) { most_awake = std::max(most_awake, sv.awake_grains()); });
    s.step(static_cast<std::uint64_t>(0.4 / kDt));  // bounces (e = 0.6) for about 0.2 s
    EXPECT_EQ(most_awake, 1u);  // the dropped grain only
    for (std::uint32_t id = 0; id < 500; ++id)
        EXPECT_EQ(Vector3d(s.particles().position_m.col(static_cast<Eigen::Index>(s.index_of(id)))), before[id]) << id;
    const auto k = static_cast<Eigen::Index>(s.index_of(500));
    EXPECT_TRUE(s.particles().asleep[static_cast<std::size_t>(k)]) << s.particles().velocity_m_s.col(k).transpose();
    // It fell onto the bed and stayed on it (y down): at most a grain below the highest centre.
    EXPECT_GT(s.particles().position_m(1, k), drop.y() + 1e-3);
    EXPECT_LT(s.particles().position_m(1, k), drop.y() + 4e-3 + 2.5e-3);
}

TEST(Sleep, HeldGrainsNeverWakeWhileTheRestOfTheBedDoes)
{
    // The sleeping bed (waking on), half of it held (x < 0: Solver::hold_sleepers, as an impact
    // holds its far bed), the drop 4 mm off the axis on the other half.
    Solver s(bed_config(true), settled_bed());
    s.sleep_quiet_grains();
    s.step(static_cast<std::uint64_t>(0.05 / kDt));
    ASSERT_EQ(s.awake_grains(), 0u);
    std::size_t left = 0;
    for (std::size_t i = 0; i < s.particles().size(); ++i)
        left += s.particles().position_m(0, static_cast<Eigen::Index>(i)) < 0.0;
    const std::size_t held = s.hold_sleepers([](const Vector3d& x) { return x.x() < 0.0; });
    EXPECT_EQ(held, left);
    EXPECT_EQ(s.held_grains(), left);
    EXPECT_EQ(s.awake_grains(), 0u);  // holding wakes nothing
    std::vector<Vector3d> before(500);
    for (std::uint32_t id = 0; id < 500; ++id)
        before[id] = s.particles().position_m.col(static_cast<Eigen::Index>(s.index_of(id)));
    Vector3d drop;
    with_dropped_grain(s.particles(), drop);
    s.modify_particles().append({grain(drop, {0, 2.0, 0})});  // hard enough to reach the held half
    std::set<std::uint32_t> woke;
    record_woken_bed_grains(s, woke);
    s.step(static_cast<std::uint64_t>(0.03 / kDt));
    // The free half woke where the drop hit; not one held grain woke or moved, though the woken
    // grains beside them pushed on them.
    EXPECT_GT(woke.size(), 10u);
    std::size_t woke_next_to_held = 0;
    for (const std::uint32_t id : woke) {
        EXPECT_GE(before[id].x(), 0.0) << "held grain " << id << " woke";
        woke_next_to_held += before[id].x() < 2.9e-3;
    }
    EXPECT_GT(woke_next_to_held, 0u);  // the disturbance reached the held half's edge
    for (std::uint32_t id = 0; id < 500; ++id) {
        if (before[id].x() >= 0.0) continue;
        EXPECT_EQ(Vector3d(s.particles().position_m.col(static_cast<Eigen::Index>(s.index_of(id)))), before[id]) << id;
    }
    EXPECT_EQ(s.held_grains(), left);
}

TEST(Sleep, ContactHistorySurvivesSleepAndWakeBitForBit)
{
    Solver s(bed_config(true), settled_bed());
    s.step(static_cast<std::uint64_t>(0.05 / kDt));
    ASSERT_EQ(s.neighbor_lists().active_count(), 0u);  // every contact frozen
    set_all_asleep(s, 0);
    s.step(0);  // everything listed again: the frozen histories come back
    const auto thawed = histories(s);
    EXPECT_GT(thawed.size(), 400u);
    set_all_asleep(s, 1);
    s.step(0);
    ASSERT_EQ(s.neighbor_lists().active_count(), 0u);
    set_all_asleep(s, 0);
    s.step(0);
    EXPECT_TRUE(histories(s) == thawed);
}

/// A ContactField's grain contacts by (lower id, higher id), the history seen from the lower id,
/// and its wall contacts by (grain, wall).
struct ContactMaps {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<double>> pairs, walls;
};
ContactMaps maps_of(const ContactField& c)
{
    ContactMaps m;
    const auto w = static_cast<std::size_t>(c.width);
    for (std::size_t k = 0; k < c.pair_count(); ++k) {
        std::uint32_t a = c.pair_grains[2 * k], b = c.pair_grains[2 * k + 1];
        const double sign = a < b ? 1.0 : -1.0;
        if (a > b) std::swap(a, b);
        std::vector<double>& v = m.pairs[{a, b}];
        EXPECT_TRUE(v.empty()) << "contact " << a << "-" << b << " twice";
        for (std::size_t q = 0; q < w; ++q) v.push_back(sign * c.pair_history[w * k + q]);
    }
    for (std::size_t k = 0; k < c.wall_count(); ++k)
        m.walls[{c.wall_grains[k], c.wall_index[k]}] =
            std::vector<double>(c.wall_history.begin() + static_cast<std::ptrdiff_t>(w * k),
                                c.wall_history.begin() + static_cast<std::ptrdiff_t>(w * (k + 1)));
    return m;
}

TEST(Sleep, ContactsHandedToANewSolverComeBackWholeAsleepAndAwake)
{
    // A settled bed's contacts (what a prepared bed hands to the impact run), read out...
    Solver a(bed_config(false), settled_bed());
    a.step(200);
    const ContactField c = a.contact_history();
    ASSERT_EQ(c.width, 6);  // tangential + EPSD2 rolling
    const ContactMaps want = maps_of(c);
    EXPECT_GT(want.pairs.size(), 600u);
    EXPECT_GT(want.walls.size(), 50u);
    EXPECT_TRUE(histories(a) == want.pairs);
    // ...taken by a new solver on the same grains: the same contacts, the same bits.
    Solver b(bed_config(false), a.particles());
    EXPECT_TRUE(histories(b).empty());  // a new solver starts every contact unloaded
    b.seed_contact_history(c);
    EXPECT_TRUE(histories(b) == want.pairs);
    const ContactMaps got = maps_of(b.contact_history());
    EXPECT_TRUE(got.pairs == want.pairs);
    EXPECT_TRUE(got.walls == want.walls);
    // A sleeping solver: every grain asleep at once, every contact frozen, and all of them read out
    // and given back when the grains wake.
    Solver z(bed_config(true), a.particles());
    z.seed_contact_history(c);
    EXPECT_EQ(z.sleep_quiet_grains(), a.particles().size());
    z.step(0);
    ASSERT_EQ(z.neighbor_lists().active_count(), 0u);
    const ContactMaps frozen = maps_of(z.contact_history());
    EXPECT_TRUE(frozen.pairs == want.pairs);
    EXPECT_TRUE(frozen.walls == want.walls);
    set_all_asleep(z, 0);
    z.step(0);
    EXPECT_TRUE(histories(z) == want.pairs);
    // With the history the grains' forces are the settled bed's; without it they are not (a bed
    // held up by friction: sim/README.md, "The bed's contacts"). The median net force per weight:
    const auto median_unbalance = [](const Solver& s) {
        std::vector<double> u;
        const Particles& p = s.particles();
        for (std::size_t i = 0; i < p.size(); ++i) {
            const double mg = p.mass_kg[i] * 9.81;
            u.push_back((p.force_n.col(static_cast<Eigen::Index>(i)) + Vector3d(0, mg, 0)).norm() / mg);
        }
        std::nth_element(u.begin(), u.begin() + static_cast<std::ptrdiff_t>(u.size() / 2), u.end());
        return u[u.size() / 2];
    };
    Solver fresh(bed_config(false), a.particles());
    const double settled = median_unbalance(a), seeded = median_unbalance(b), unloaded = median_unbalance(fresh);
    // Measured: 0.239 m g settled (this bed still rings), 0.243 seeded, 1.2 unloaded.
    EXPECT_NEAR(seeded, settled, 0.05 * settled);
    EXPECT_GT(unloaded, 3.0 * settled);
}

TEST(Sleep, CollisionWithASleepingGrainIsTheCollisionWithARestingOne)
{
    // No gravity: grain 0 at rest (asleep in the first run), grain 1 hits it off-centre.
    std::vector<Eigen::Matrix3Xd> x, v;
    for (const bool sleeping : {false, true}) {
        SolverConfig c = basic_config(0.6, 0.5, 0.1, RollingModel::Epsd2, 2e-6);
        if (sleeping) c.sleep = sleep_settings();
        Particles p;
        p.append({grain({0, 0, 0}, Vector3d::Zero()), grain({-0.006, 0.0005, 0}, {0.5, 0, 0})});
        Solver s(c, p);
        if (sleeping) {
            EXPECT_EQ(s.sleep_quiet_grains(), 1u);
            EXPECT_TRUE(s.particles().asleep[s.index_of(0)]);
        }
        s.step(12000);  // contact at about 7 ms
        EXPECT_FALSE(s.particles().asleep[s.index_of(0)]);
        const GrainField f = to_grain_field(s.particles(), {"grain"}, s.time_s());
        x.push_back(f.position_m);
        v.push_back(f.velocity_m_s);
        const double m = s.particles().mass_kg[0];
        const Vector3d momentum = m * (f.velocity_m_s.col(0) + f.velocity_m_s.col(1));
        EXPECT_NEAR((momentum - m * Vector3d(0.5, 0, 0)).norm(), 0.0, 1e-15 * m) << "sleeping " << sleeping;
        EXPECT_GT(f.velocity_m_s.col(0).norm(), 0.05);  // it was hit
    }
    EXPECT_EQ(std::memcmp(x[0].data(), x[1].data(), sizeof(double) * x[0].size()), 0);
    EXPECT_EQ(std::memcmp(v[0].data(), v[1].data(), sizeof(double) * v[0].size()), 0);
}

/// The settled bed, asleep, with a 10 mm projectile coming in at 1 m/s.
Solver impact(int threads, double drift_m = 0.0)
{
    Particles p = settled_bed();
    double top = 1.0;
    for (Eigen::Index i = 0; i < p.position_m.cols(); ++i) top = std::min(top, p.position_m(1, i));
    p.add(Sphere{{0.001, top - 0.0065, 0.0005}, {0.3, 1.0, 0}, {0, 0, 30}, 0.005, 7865, 2});
    SolverConfig c = bed_config(true, threads);
    c.sleep.drift_m = drift_m;
    Solver s(c, p);
    s.sleep_quiet_grains();
    return s;
}

TEST(Sleep, ImpactIsBitIdenticalForAnyThreadCount)
{
    std::vector<Eigen::Matrix3Xd> x;
    std::vector<SolverStats> st;
    for (double drift : {0.0, 10e-6}) {  // the speed alone, and with a drift limit
        x.clear();
        st.clear();
        for (int threads : {1, 2, 3}) {
            Solver s = impact(threads, drift);
            s.step(3000);
            x.push_back(to_grain_field(s.particles(), {"grain", "wall", "projectile"}, s.time_s()).position_m);
            st.push_back(s.stats());
        }
        EXPECT_GT(st[0].wakes, 10u);
        EXPECT_GT(st[0].awake_grains, 0u);
        for (std::size_t k = 1; k < x.size(); ++k) {
            EXPECT_EQ(std::memcmp(x[0].data(), x[k].data(), sizeof(double) * x[0].size()), 0) << "run " << k;
            EXPECT_EQ(st[k].wakes, st[0].wakes);
            EXPECT_EQ(st[k].sleeps, st[0].sleeps);
        }
    }
}

TEST(Sleep, SavedStateContinuesBitForBit)
{
    // With a drift limit: the quiet anchors are part of the state.
    Solver a = impact(2, 10e-6);
    a.step(1500);
    std::vector<std::byte> bytes;
    StateWriter w(bytes);
    a.save_state(w);
    a.step(1500);
    Solver b = impact(1, 10e-6);
    StateReader r(bytes.data(), bytes.size(), "state");
    b.load_state(r);
    b.step(1500);
    EXPECT_EQ(a.stats().wakes, b.stats().wakes);
    const Eigen::Matrix3Xd xa = a.particles().position_m, xb = b.particles().position_m;
    EXPECT_EQ(std::memcmp(xa.data(), xb.data(), sizeof(double) * xa.size()), 0);
}

TEST(Sleep, StateSavedAtAnyStepContinuesBitForBit)
{
    // Saved at every third step while the bed around the struck spot falls asleep and wakes
    // (grains fall asleep between list rebuilds, and the wake test covers the sleepers listed at the
    // last one: that set is state; a load that derived it again left the run at steps 4641-4652,
    // 5637-5660, 5875-5913 of this one), each continued 60 steps against the uninterrupted run.
    constexpr int kFrom = 4500, kTo = 6000, kEvery = 3, kAhead = 60;
    Solver a = impact(1);
    a.step(kFrom);
    std::map<int, std::vector<std::byte>> saved;
    std::map<int, std::pair<Eigen::Matrix3Xd, std::vector<std::uint8_t>>> want;
    for (int k = kFrom; k <= kTo + kAhead; ++k) {
        if (k <= kTo && (k - kFrom) % kEvery == 0) {
            StateWriter w(saved[k]);
            a.save_state(w);
        }
        if (k >= kFrom + kAhead && (k - kFrom - kAhead) % kEvery == 0)
            want[k] = {a.particles().position_m, a.particles().asleep};
        a.step(1);
    }
    int differ = 0;
    for (const auto& [k, bytes] : saved) {
        Solver b = impact(1);
        StateReader r(bytes.data(), bytes.size(), "state");
        b.load_state(r);
        b.step(kAhead);
        const auto& [x, asleep] = want.at(k + kAhead);
        const bool same = b.particles().position_m == x && b.particles().asleep == asleep;
        differ += same ? 0 : 1;
        if (!same && differ <= 5)
            ADD_FAILURE() << "saved at step " << k << ": not the same run " << kAhead << " steps on";
    }
    EXPECT_EQ(differ, 0);
    EXPECT_GT(a.stats().sleeps, 0u);
    EXPECT_GT(a.stats().wakes, 0u);
}

}  // namespace
}  // namespace cratersim::sim

namespace cratersim::sim {
namespace {

/// Steps the drop scene one step at a time for `steps` steps, calling `check` after each.
template <class F>
void drop_steps(int steps, F&& check)
{
    Solver s(bed_config(true), settled_bed());
    s.sleep_quiet_grains();
    s.step(100);
    Vector3d drop;
    const Particles dropped = with_dropped_grain(settled_bed(), drop);
    s.modify_particles().append({grain(drop, {0, 0.5, 0})});
    for (int k = 0; k < steps; ++k) {
        s.step(1);
        check(s);
    }
}

TEST(Sleep, ListedRowsHoldEveryTouchingNeighbour)
{
    // Every grain of the active block lists every grain it touches, sleeping or not, listed or not
    // (a brute-force search), through rebuilds that move grains into and out of the lists.
    int missing = 0, rows = 0;
    drop_steps(1500, [&](const Solver& s) {
        const NeighborLists& L = s.neighbor_lists();
        const Particles& p = s.particles();
        std::vector<std::set<std::size_t>> listed(L.active_count());
        for (std::size_t i = 0; i < L.active_count(); ++i)
            for (std::uint32_t k = L.pair_offsets[i]; k < L.pair_offsets[i + 1]; ++k) {
                listed[i].insert(L.pair_j[k]);
                if (L.pair_j[k] < L.active_count()) listed[L.pair_j[k]].insert(i);
            }
        // Raw coordinates and a cheap test along x first (|dx| >= r_i + r_j cannot touch): the
        // same answer, fast enough in the sanitizer build (Debug, no inlining of Eigen).
        const double* x = p.position_m.data();
        for (std::size_t i = 0; i < L.active_count(); ++i, ++rows)
            for (std::size_t j = 0; j < L.small_count(); ++j) {
                if (j == i) continue;
                const double reach = p.radius_m[i] + p.radius_m[j];
                const double dx = x[3 * i] - x[3 * j];
                if (dx >= reach || -dx >= reach) continue;
                const double dy = x[3 * i + 1] - x[3 * j + 1], dz = x[3 * i + 2] - x[3 * j + 2];
                const double gap = std::sqrt(dx * dx + dy * dy + dz * dz) - reach;
                if (gap < 0.0 && !listed[i].count(j)) ++missing;
            }
    });
    EXPECT_GT(rows, 1500);
    EXPECT_EQ(missing, 0);
}

TEST(Sleep, ListedSleeperForceIsTheSumOfItsContacts)
{
    // A listed sleeper's force (its wake test) is that of all its contacts, though its contacts
    // with other sleepers come as one frozen sum: the law evaluated here contact by contact.
    int checked = 0;
    double worst = 0.0;
    drop_steps(600, [&](const Solver& s) {
        const NeighborLists& L = s.neighbor_lists();
        const Particles& p = s.particles();
        const ContactTable& t = s.config().contacts;
        for (std::size_t i = 0; i < L.active_count(); ++i) {
            if (!p.asleep[i] || L.wall_offsets[i + 1] > L.wall_offsets[i]) continue;  // walls: not summed here
            Vector3d f = Vector3d::Zero();
            auto add = [&](std::size_t a, std::size_t b, const PairHistory* h, double sign) {
                const Vector3d d =
                    p.position_m.col(static_cast<Eigen::Index>(a)) - p.position_m.col(static_cast<Eigen::Index>(b));
                const double r = d.norm();
                if (r >= p.radius_m[a] + p.radius_m[b]) return;
                detail::ContactInput c;
                for (int q = 0; q < 3; ++q) {
                    c.en[q] = d[q] / r;
                    c.vr[q] = p.velocity_m_s(q, static_cast<Eigen::Index>(a)) -
                              p.velocity_m_s(q, static_cast<Eigen::Index>(b));
                    c.wi[q] = p.angular_velocity_rad_s(q, static_cast<Eigen::Index>(a));
                    c.wj[q] = p.angular_velocity_rad_s(q, static_cast<Eigen::Index>(b));
                }
                c.r = r;
                c.deltan = p.radius_m[a] + p.radius_m[b] - r;
                c.ri = p.radius_m[a];
                c.rj = p.radius_m[b];
                c.reff = c.ri * c.rj / (c.ri + c.rj);
                c.meff = p.mass_kg[a] * p.mass_kg[b] / (p.mass_kg[a] + p.mass_kg[b]);
                double hh[6];
                std::copy(h, h + 6, hh);
                detail::ContactOutput o;
                using Law = ContactLaw<NormalModel::Hertz, DampingModel::Restitution, TangentialModel::History,
                                       RollingModel::Epsd2>;
                detail::contact_law<Law, false, false>(t.params(0, 0), c, hh, kDt, o);
                for (int q = 0; q < 3; ++q) f[q] += sign * o.f[q];
            };
            for (std::uint32_t k = L.pair_offsets[i]; k < L.pair_offsets[i + 1]; ++k)
                add(i, L.pair_j[k], L.pair_history.data() + 6 * k, 1.0);
            for (std::uint32_t q = L.rev_offsets[i]; q < L.rev_offsets[i + 1]; ++q) {
                const std::uint32_t k = L.rev_pair[q];
                std::size_t row = 0;
                while (L.pair_offsets[row + 1] <= k) ++row;
                add(row, i, L.pair_history.data() + 6 * k, -1.0);
            }
            // The step evaluated its contacts with awake bodies with the history update and the
            // half-step velocities, this sum after them: equal to the law's round-off.
            const double err = (f - p.force_n.col(static_cast<Eigen::Index>(i))).norm() / (p.mass_kg[i] * 9.81);
            worst = std::max(worst, err);
            ++checked;
        }
    });
    EXPECT_GT(checked, 500);
    EXPECT_LT(worst, 1e-6);
}

}  // namespace
}  // namespace cratersim::sim
