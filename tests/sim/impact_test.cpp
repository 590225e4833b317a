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
