// SPDX-License-Identifier: MIT
// The impact run: launch on the ballistic path, end criteria, state save/load bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/errors.h"
#include "core/scene.h"
#include "sim/bed.h"
#include "sim/impact.h"

namespace cratersim::sim {
namespace {

/// A small scene: 9 mm projectile, 40 mm container, 12 mm deep; fast-running settings.
Scene small_scene(double alpha_deg, double speed, const std::string& extra = "")
{
    Scene s = load_scene_text(
        "[bed]\ndiameter_m = 0.04\nheight_m = 0.012\n[projectile]\ndiameter_m = 0.009\n"
        "[impact]\nalpha_deg = " +
            std::to_string(alpha_deg) + "\nspeed_m_s = " + std::to_string(speed) +
            "\n[run]\nthreads = 1\ntrajectory_every_steps = 20\nend_time_s = 0.05\n" + extra,
        "impact_test.toml");
    return s;
}

/// One grain resting on the floor against the wall: a bed that never meets the projectile.
GrainField lone_grain(const Scene& s)
{
    GrainField f;
    f.resize(1);
    const double r = 0.5 * s.grains.mean_diameter_m();
    f.position_m.col(0) = Eigen::Vector3d(0.5 * s.bed.diameter_m - r, s.bed.height_m - r, 0.0);
    f.radius_m(0) = r;
    f.material_names = {s.grains.material};
    return f;
}

/// Grains on a jittered lattice filling the container up to about the surface (not settled: they
/// move, which is what the state tests need).
GrainField lattice_bed(const Scene& s, std::size_t n)
{
    PackingSpec p;
    p.container_radius_m = 0.5 * s.bed.diameter_m;
    p.floor_y_m = s.bed.height_m;
    p.grain_count = n;
    p.diameters_m = s.grains.diameters_m;
    p.number_weights = s.grains.number_weights;
    p.density_kg_m3 = s.grain_material().density_kg_m3;
    const std::vector<Sphere> spheres = lattice_packing(p);
    GrainField f;
    f.resize(spheres.size());
    for (std::size_t i = 0; i < spheres.size(); ++i) {
        f.position_m.col(static_cast<Eigen::Index>(i)) = spheres[i].position_m;
        f.radius_m(static_cast<Eigen::Index>(i)) = spheres[i].radius_m;
    }
    f.material_names = {s.grains.material};
    return f;
}

TEST(Launch, StartsOnTheBallisticPathToTheImpactPoint)
{
    Scene s = small_scene(30.0, 2.0);
    s.impact.point_m = {-0.004, 0.002};
    const Launch l = scene_launch(s);
    const double g = s.gravity_m_s2, tau = l.time_to_contact_s, r = 0.0045;
    const double a = 30.0 * std::numbers::pi / 180.0;
    const Eigen::Vector3d v(2.0 * std::cos(a), 2.0 * std::sin(a), 0.0);
    EXPECT_DOUBLE_EQ(l.gap_m, 0.5 * s.grains.mean_diameter_m());
    EXPECT_NEAR(l.position_m.y(), -r - l.gap_m, 1e-15);  // lowest point `gap` above the surface
    const Eigen::Vector3d x = l.position_m + l.velocity_m_s * tau + Eigen::Vector3d(0, 0.5 * g * tau * tau, 0);
    EXPECT_NEAR((x - Eigen::Vector3d(-0.004, -r, 0.002)).norm(), 0.0, 1e-15);
    EXPECT_NEAR((l.velocity_m_s + Eigen::Vector3d(0, g * tau, 0) - v).norm(), 0.0, 1e-14);
}

TEST(Launch, GapShrinksWhenTheVerticalSpeedCannotReachIt)
{
    // 0.05 m/s at 10 deg: vy = 8.7 mm/s climbs back only 3.9 um: the gap is half of that.
    const Scene s = small_scene(10.0, 0.05);
    const Launch l = scene_launch(s);
    const double vy = 0.05 * std::sin(10.0 * std::numbers::pi / 180.0);
    EXPECT_NEAR(l.gap_m, 0.25 * vy * vy / s.gravity_m_s2, 1e-18);
    EXPECT_GT(l.time_to_contact_s, 0.0);
}

TEST(Impact, FreeFlightFollowsTheParabolaAndSpinIsKept)
{
    Scene s = small_scene(45.0, 1.0);
    s.impact.spin.vector_rad_s = {0.0, 300.0, 0.0};
    ImpactRun run(s, lone_grain(s));
    run.advance(3);
    const Trajectory t = run.trajectory();
    ASSERT_EQ(t.size(), 4u);
    const Launch& l = run.launch();
    for (std::size_t k = 0; k < t.size(); ++k) {
        const double tk = t.time_s[k];
        const Eigen::Vector3d x =
            l.position_m + l.velocity_m_s * tk + Eigen::Vector3d(0, 0.5 * s.gravity_m_s2 * tk * tk, 0);
        EXPECT_NEAR((t.position_m.col(static_cast<Eigen::Index>(k)) - x).norm(), 0.0, 1e-14) << k;
        EXPECT_EQ(t.angular_velocity_rad_s.col(static_cast<Eigen::Index>(k)), Eigen::Vector3d(0.0, 300.0, 0.0));
    }
    EXPECT_NEAR(t.time_s[3], 3 * 20 * s.run.dt_s, 1e-15);
}

TEST(Impact, TimeCapEndsTheRun)
{
    Scene s = small_scene(60.0, 1.0);
    s.run.end_time_s = 2e-4;
    ImpactRun run(s, lone_grain(s));
    run.advance(1000);
    EXPECT_TRUE(run.finished());
    EXPECT_EQ(run.status().projectile_end, ImpactEnd::TimeCap);
    EXPECT_EQ(run.status().run_end, ImpactEnd::TimeCap);
    EXPECT_EQ(run.status().steps, 100u);  // 2e-4 s / 2e-6 s, in samples of 20 steps
}

TEST(Impact, BounceOffAShallowFloorIsRebounding)
{
    // Floor 1 mm below the surface: the projectile touches y = 0, hits the floor (e = 0.6) and
    // flies up at 0.6 x 2.6 m/s, far more than half a diameter: rebounding. The bed (one grain at
    // rest) is quiet, so the run ends at rest once rest_hold_s has passed.
    Scene s = small_scene(60.0, 3.0);
    s.bed.height_m = 0.001;
    ImpactRun run(s, lone_grain(s));
    run.advance(100000);
    ASSERT_TRUE(run.finished());
    EXPECT_EQ(run.status().projectile_end, ImpactEnd::Rebounding);
    EXPECT_EQ(run.status().run_end, ImpactEnd::Rest);
    EXPECT_TRUE(run.status().contacted);
    const Trajectory t = run.trajectory();
    const auto last = static_cast<Eigen::Index>(t.size() - 1);
    EXPECT_LT(t.velocity_m_s(1, last), 0.0);  // moving up
    EXPECT_LT(t.position_m(1, last) + 0.0045, -0.25 * 0.009);  // clear of the surface
    EXPECT_GE(run.status().time_s - t.time_s.back(), s.run.rest_hold_s - 1e-12);  // bed held at rest
}

TEST(Impact, AGrainMovingFarFromTheCraterIsAStragglerNotWaitedFor)
{
    // The shallow-floor rebound of the test above, but the bed's one grain rolls at 0.5 m/s on the
    // far side of the container from where the projectile goes (+x). Along the wall (the new user's
    // grain orbiting the cylinder), it is a straggler whatever the rest region: with a region 2 D_p
    // wide (18 mm) and with one that holds the whole container. Away from the wall but inside the
    // region, it is waited for.
    const auto rolling = [](const Scene& s, double radius) {
        GrainField f = lone_grain(s);
        f.position_m(0, 0) = -radius;
        f.velocity_m_s.col(0) = Eigen::Vector3d(0.0, 0.0, 0.5);
        return f;
    };
    Scene s = small_scene(60.0, 3.0, "rest_region_factor = 1e-3\n");
    s.bed.height_m = 0.001;
    const double at_wall = 0.5 * s.bed.diameter_m - 0.5 * s.grains.mean_diameter_m();
    ImpactRun run(s, rolling(s, at_wall));
    EXPECT_DOUBLE_EQ(run.rest_region_m(), 2.0 * s.projectile.diameter_m);
    run.advance(100000);
    ASSERT_TRUE(run.finished());
    EXPECT_EQ(run.status().projectile_end, ImpactEnd::Rebounding);
    EXPECT_EQ(run.status().run_end, ImpactEnd::Rest);
    EXPECT_EQ(run.status().stragglers, 1u);
    EXPECT_GT(run.status().straggler_max_speed_m_s, s.run.rest_grain_speed_m_s);
    EXPECT_LT(run.status().max_region_grain_speed_m_s, s.run.rest_grain_speed_m_s);
    EXPECT_NEAR(run.status().straggler_mean_radius_m, at_wall, 1e-3);
    const auto samples = run.status().steps / static_cast<std::uint64_t>(s.run.trajectory_every_steps);

    Scene wide = s;
    wide.run.rest_region_factor = 100.0;
    ImpactRun along_wall(wide, rolling(wide, at_wall));
    EXPECT_GT(along_wall.rest_region_m(), s.bed.diameter_m);
    along_wall.advance(100000);
    ASSERT_TRUE(along_wall.finished());
    EXPECT_EQ(along_wall.status().run_end, ImpactEnd::Rest);
    EXPECT_EQ(along_wall.status().steps, run.status().steps);
    EXPECT_EQ(along_wall.status().stragglers, 1u);

    // Above the surface at the wall: moving along it (held up by the wall, orbiting) it is a
    // straggler; flying inwards at the same speed it lands in the region and matters (first sample).
    const auto airborne = [&](const Eigen::Vector3d& v) {
        GrainField f = lone_grain(wide);
        f.position_m.col(0) = Eigen::Vector3d(-at_wall, -0.005, 0.0);
        f.velocity_m_s.col(0) = v;
        return ImpactRun(wide, f).status();
    };
    EXPECT_EQ(airborne(Eigen::Vector3d(0.0, 0.0, 0.5)).stragglers, 1u);
    const ImpactStatus inwards = airborne(Eigen::Vector3d(0.5, 0.0, 0.0));
    EXPECT_EQ(inwards.stragglers, 0u);
    EXPECT_DOUBLE_EQ(inwards.max_region_grain_speed_m_s, 0.5);

    // Rolling inside the region, beside the impact point and 7 mm from the axis (out of the 12.5 mm
    // wall band, clear of the projectile): it matters, and the run waits for it.
    GrainField near = lone_grain(wide);
    near.position_m(0, 0) = -0.003;
    near.position_m(2, 0) = -0.0065;
    near.velocity_m_s.col(0) = Eigen::Vector3d(0.1, 0.0, 0.0);
    ImpactRun inside(wide, near);
    inside.advance(samples);
    EXPECT_EQ(inside.status().steps, run.status().steps);
    EXPECT_FALSE(inside.finished());
    EXPECT_EQ(inside.status().stragglers, 0u);
    EXPECT_GT(inside.status().max_region_grain_speed_m_s, s.run.rest_grain_speed_m_s);
}

TEST(Impact, ReachingTheWallRegionAboveTheSurfaceIsLeavingTheDomain)
{
    // Aimed at 5 deg at a point past the wall region: it gets there still above the surface.
    Scene s = small_scene(5.0, 2.0);
    s.impact.point_m = {0.018, 0.0};
    ImpactRun run(s, lone_grain(s));
    run.advance(100000);
    ASSERT_TRUE(run.finished());
    EXPECT_EQ(run.status().projectile_end, ImpactEnd::LeftDomain);
    EXPECT_FALSE(run.status().reached_wall_in_bed);
    const Trajectory t = run.trajectory();
    const auto last = static_cast<Eigen::Index>(t.size() - 1);
    EXPECT_LT(t.position_m(1, last) + 0.0045, 0.0);
    EXPECT_GE(std::hypot(t.position_m(0, last), t.position_m(2, last)) + 0.0045,
              0.02 - 0.5 * s.grains.mean_diameter_m());
}

TEST(Impact, ReachingTheWallInsideTheBedIsFlaggedNotLeaving)
{
    // Into the (grain-less) bed at 5 deg from 12 mm off-centre: it meets the wall below the
    // surface. That is a bed too small, not a ricochet: flagged, and the run goes on.
    Scene s = small_scene(5.0, 2.0);
    s.impact.point_m = {0.012, 0.0};
    s.run.end_time_s = 0.03;
    ImpactRun run(s, lone_grain(s));
    run.advance(100000);
    ASSERT_TRUE(run.finished());
    EXPECT_TRUE(run.status().reached_wall_in_bed);
    EXPECT_NE(run.status().projectile_end, ImpactEnd::LeftDomain);
}

bool same_field(const GrainField& a, const GrainField& b) { return a == b; }

TEST(Impact, SavedStateContinuesBitForBit)
{
    Scene s = small_scene(45.0, 1.5, "");
    s.output.snapshot_interval_s = 4e-4;
    const GrainField bed = lattice_bed(s, 700);
    ImpactRun whole(s, bed);
    whole.advance(60);

    ImpactRun first(s, bed);
    first.advance(30);
    std::vector<std::byte> state;
    StateWriter w(state);
    first.save(w);

    Scene s2 = s;
    s2.run.threads = 2;
    ImpactRun resumed(s2, bed);
    StateReader r(state.data(), state.size(), "state");
    resumed.load(r);
    EXPECT_EQ(r.remaining(), 0u);
    EXPECT_EQ(resumed.status().steps, first.status().steps);
    resumed.advance(30);

    EXPECT_EQ(resumed.status().steps, whole.status().steps);
    EXPECT_TRUE(same_field(resumed.grain_field(), whole.grain_field()));
    EXPECT_EQ(resumed.trajectory(), whole.trajectory());
    ASSERT_EQ(resumed.snapshots().size(), whole.snapshots().size());
    EXPECT_GE(whole.snapshots().size(), 3u);
    for (std::size_t k = 0; k < whole.snapshots().size(); ++k)
        EXPECT_TRUE(same_field(resumed.snapshots()[k], whole.snapshots()[k]));
    // The projectile really was in the bed: the test compares contacts, not free flight.
    EXPECT_TRUE(whole.status().contacted);
}

TEST(Impact, TheFarBedIsHeldAndNeverMoves)
{
    // An 80 mm bed whose live region (margins of 1 <d>: the auto container of this impact) is
    // narrower and shallower than the bed: the grains outside it start asleep and stay put while
    // the projectile digs in and the unsettled lattice inside slumps.
    Scene s = small_scene(90.0, 1.0, "");
    s.bed.diameter_m = 0.08;
    s.bed.wall_margin_diameters = 1.0;
    s.bed.floor_margin_diameters = 1.0;
    s.run.grow_live_region = false;  // the region as sized (growing: the test below)
    const LiveRegion live = live_region(s);
    ASSERT_TRUE(live.radial);
    ASSERT_LT(live.diameter_m, 0.75 * s.bed.diameter_m);
    const GrainField bed = lattice_bed(s, 2500);
    std::size_t outside = 0;
    for (Eigen::Index i = 0; i < bed.position_m.cols(); ++i)
        outside += live.held(bed.position_m(0, i), bed.position_m(1, i), bed.position_m(2, i));
    ASSERT_GT(outside, 100u);
    ImpactRun run(s, bed);
    EXPECT_EQ(run.held_grains(), outside);
    EXPECT_EQ(run.solver().held_grains(), outside);
    run.advance(500);  // 20 ms
    ASSERT_TRUE(run.status().contacted);
    const GrainField now = run.grain_field();
    std::size_t moved_inside = 0;
    for (Eigen::Index i = 0; i < bed.position_m.cols(); ++i) {
        const bool held = live.held(bed.position_m(0, i), bed.position_m(1, i), bed.position_m(2, i));
        const bool moved = now.position_m.col(i) != bed.position_m.col(i);
        if (held) EXPECT_FALSE(moved) << "held grain " << i << " moved";
        else moved_inside += moved;
    }
    EXPECT_GT(moved_inside, 50u);
    EXPECT_EQ(run.solver().held_grains(), outside);
    // Off, or with sleeping off: nothing is held.
    Scene off = s;
    off.run.hold_far_bed = false;
    EXPECT_EQ(ImpactRun(off, bed).held_grains(), 0u);
    off = s;
    off.run.sleeping = false;
    EXPECT_EQ(ImpactRun(off, bed).held_grains(), 0u);
}

bool same_circle(const LiveRegion& a, const LiveRegion& b)
{
    return a.center_m == b.center_m && a.diameter_m == b.diameter_m && a.height_m == b.height_m &&
           a.radial == b.radial && a.floor == b.floor;
}

TEST(Impact, TheLiveRegionGrowsWhereTheProjectileGoesFurtherThanItWasSizedFor)
{
    // 60 deg, 2 m/s on an 80 mm bed of an unsettled lattice, the live region sized with margins of
    // 1 <d> (and no D_p floor): the projectile runs further downrange than the estimate, and its
    // crater disk (the capsule radius about it) would reach out of the region; the region grows
    // around it.
    Scene s = small_scene(60.0, 2.0, "");
    s.bed.diameter_m = 0.08;
    s.bed.wall_margin_diameters = 1.0;
    s.bed.floor_margin_diameters = 1.0;
    s.bed.wall_distance_projectile_diameters = 0.0;
    ASSERT_TRUE(s.run.grow_live_region);  // the default
    const LiveRegion start = live_region(s);
    ASSERT_TRUE(start.radial);
    const double disk = estimate_bed_size(s).capsule_radius_m, r_p = 0.5 * s.projectile.diameter_m;
    const GrainField bed = lattice_bed(s, 2500);
    const auto disk_out = [&](const ImpactRun& run) {
        const Eigen::Vector3d x = run.status().projectile_position_m;
        const LiveRegion& z = run.live_region();
        return x.y() + r_p >= 0.0 && z.radial &&
               std::hypot(x.x() - z.center_m[0], x.z() - z.center_m[1]) + disk > 0.5 * z.diameter_m + 1e-12;
    };
    // As sized (off): the disk leaves the region, nothing is released.
    Scene off = s;
    off.run.grow_live_region = false;
    ImpactRun fixed(off, bed);
    bool left = false;
    for (int k = 0; k < 500; ++k) {
        fixed.advance(1);
        left = left || disk_out(fixed);
    }
    EXPECT_TRUE(left);
    EXPECT_TRUE(fixed.live_growths().empty());
    EXPECT_EQ(fixed.solver().held_grains(), fixed.held_grains());

    // Grown: at every sample the disk is inside; each growth holds the region before it.
    ImpactRun run(s, bed);
    const std::size_t held = run.held_grains();
    ASSERT_GT(held, 100u);
    std::int64_t first_growth = -1;
    LiveRegion before = start;
    for (int k = 0; k < 500; ++k) {
        run.advance(1);
        EXPECT_FALSE(disk_out(run)) << "t = " << run.status().time_s;
        const LiveRegion& z = run.live_region();
        if (!same_circle(z, before)) {
            if (first_growth < 0) first_growth = k;
            const double shift = std::hypot(z.center_m[0] - before.center_m[0], z.center_m[1] - before.center_m[1]);
            EXPECT_LE(shift + 0.5 * before.diameter_m, 0.5 * z.diameter_m + 1e-12);
            EXPECT_GE(z.height_m, before.height_m);
            before = z;
        }
    }
    ASSERT_GE(first_growth, 0);
    ASSERT_FALSE(run.live_growths().empty());
    const LiveGrowth& g = run.live_growths().back();
    EXPECT_TRUE(same_circle(run.live_region(), before));
    EXPECT_EQ(g.diameter_m, before.diameter_m);
    EXPECT_GT(run.released_grains(), 50u);
    EXPECT_EQ(run.solver().held_grains(), held - run.released_grains());
    EXPECT_EQ(run.held_grains(), held);  // as held at the start
    // The grains still held never moved; released ones woke and moved.
    const GrainField now = run.grain_field();
    std::size_t moved_released = 0;
    for (Eigen::Index i = 0; i < bed.position_m.cols(); ++i) {
        const Eigen::Vector3d x0 = bed.position_m.col(i);
        const bool moved = now.position_m.col(i) != bed.position_m.col(i);
        if (!start.held(x0.x(), x0.y(), x0.z())) continue;
        if (run.live_region().held(x0.x(), x0.y(), x0.z())) EXPECT_FALSE(moved) << "held grain " << i << " moved";
        else moved_released += moved;
    }
    EXPECT_GT(moved_released, 10u);

    // A state saved just before the first growth continues bit for bit (the region, its growths).
    ImpactRun head(s, bed);
    head.advance(static_cast<std::uint64_t>(first_growth));
    ASSERT_TRUE(head.live_growths().empty());
    std::vector<std::byte> state;
    StateWriter w(state);
    head.save(w);
    ImpactRun resumed(s, bed);
    StateReader r(state.data(), state.size(), "state");
    resumed.load(r);
    EXPECT_EQ(r.remaining(), 0u);
    resumed.advance(static_cast<std::uint64_t>(500 - first_growth));
    EXPECT_TRUE(same_field(resumed.grain_field(), now));
    EXPECT_TRUE(same_circle(resumed.live_region(), run.live_region()));
    ASSERT_EQ(resumed.live_growths().size(), run.live_growths().size());
    EXPECT_EQ(resumed.released_grains(), run.released_grains());
    EXPECT_EQ(resumed.solver().held_grains(), run.solver().held_grains());
}

TEST(Impact, StateOfAnotherBedOrTruncatedIsRefused)
{
    Scene s = small_scene(45.0, 1.5);
    ImpactRun a(s, lattice_bed(s, 300));
    std::vector<std::byte> state;
    StateWriter w(state);
    a.save(w);

    ImpactRun other(s, lattice_bed(s, 301));
    StateReader r(state.data(), state.size(), "state");
    EXPECT_THROW(other.load(r), InputError);

    ImpactRun same(s, lattice_bed(s, 300));
    StateReader cut(state.data(), state.size() / 2, "state");
    try {
        same.load(cut);
        FAIL() << "a truncated state was accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace cratersim::sim
