// SPDX-License-Identifier: MIT
// Projectile fates of synthetic trajectories: one path per fate (shaped after the paper's Fig. 4
// cases), each threshold swept across its boundary (the fate flips exactly there and the margin
// falls to 0), exact deltas, no contact, and ricochets known only from why the run ended.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "morphology/fate.h"

namespace cratersim::morphology {
namespace {

constexpr double kRadius = 0.0125;  // D_p = 25 mm, the paper's projectile
constexpr double kSpeed = 1.0;  // m/s along the path (the classifier only reads shapes and v_y)

struct Path {
    double alpha_deg = 45.0;  // approach angle below the horizontal
    std::vector<Eigen::Vector3d> after_dp;  // vertices after contact, displacements from the contact centre / D_p
    bool ends_at_rest = true;  // last sample's velocity 0
    double radius_m = kRadius;
    double step_dp = 0.02;  // sample spacing along the path
};

// Samples the polyline: an approach of 2 D_p along (cos a, sin a, 0) ending with the centre at
// (0, -R, 0), the lowest point on the undisturbed surface (the first contact sample), then the
// vertices. Every vertex is a sample; a sample's velocity is that of the segment arriving at it.
Trajectory make_trajectory(const Path& p)
{
    const double dp = 2 * p.radius_m;
    const double a = p.alpha_deg * M_PI / 180;
    const Eigen::Vector3d contact(0, -p.radius_m, 0);
    std::vector<Eigen::Vector3d> vertices{contact - 2 * dp * Eigen::Vector3d(std::cos(a), std::sin(a), 0), contact};
    for (const Eigen::Vector3d& w : p.after_dp) vertices.push_back(contact + dp * w);
    std::vector<Eigen::Vector3d> pos, vel;
    std::vector<double> time;
    pos.push_back(vertices[0]);
    vel.push_back(kSpeed * (vertices[1] - vertices[0]).normalized());
    time.push_back(0.0);
    for (std::size_t s = 1; s < vertices.size(); ++s) {
        const Eigen::Vector3d from = vertices[s - 1], to = vertices[s];
        const double length = (to - from).norm();
        const int pieces = std::max(1, static_cast<int>(std::ceil(length / (p.step_dp * dp))));
        const Eigen::Vector3d v = kSpeed * (to - from) / length;
        for (int j = 1; j <= pieces; ++j) {
            pos.push_back(j == pieces ? to : Eigen::Vector3d(from + (to - from) * (double(j) / pieces)));
            vel.push_back(v);
            time.push_back(time.back() + length / pieces / kSpeed);
        }
    }
    if (p.ends_at_rest) vel.back().setZero();
    Trajectory t;
    t.time_s = time;
    t.position_m.resize(3, static_cast<Eigen::Index>(pos.size()));
    t.velocity_m_s.resize(3, static_cast<Eigen::Index>(pos.size()));
    t.angular_velocity_rad_s.setZero(3, static_cast<Eigen::Index>(pos.size()));
    for (std::size_t k = 0; k < pos.size(); ++k) {
        t.position_m.col(static_cast<Eigen::Index>(k)) = pos[k];
        t.velocity_m_s.col(static_cast<Eigen::Index>(k)) = vel[k];
    }
    return t;
}

FateDecision classify(const Path& p, const std::string& ended_by = "rest")
{
    return classify_fate(make_trajectory(p), p.radius_m, ended_by);
}

double feature(const Classification& c, const std::string& name)
{
    for (const auto& [k, v] : c.features)
        if (k == name) return v;
    ADD_FAILURE() << "no feature " << name;
    return NAN;
}

// The six fates, paths shaped after the paper's Fig. 4 cases (the D_p displacements are ours).
Path partial_burying()  // (a) alpha 60, V 0.5 m/s: sinks a little and stops, top well above the surface
{
    return {60, {{0.15, 0.3, 0}}};
}
Path penetration()  // (b) alpha 60, V 4 m/s: goes under and stops within 1.2 D_p of the contact
{
    return {60, {{0.8, 1.4, 0}, {1.2, 1.9, 0}}};
}
Path subsurface_glide()  // (c) alpha 30, V 9 m/s: dives, then runs 5 D_p at depth
{
    return {30, {{2, 1.2, 0}, {6, 1.7, 0}, {7, 1.65, 0}}};
}
Path subsurface_rise()  // (d) alpha 15, V 1.5 m/s: dives under, then climbs 0.9 D_p while moving 3 D_p
{
    return {15, {{1.5, 1.4, 0}, {4.5, 0.5, 0}}};
}
Path retained_ricochet()  // (e) alpha 15, V 3 m/s: shallow, climbs back to the surface, stays
{
    return {15, {{1.0, 0.4, 0}, {4.5, 0.0, 0}}};
}
Path ricochet()  // (f) alpha 15, V 8 m/s: shallow dip, then flies off
{
    return {15, {{1.0, 0.3, 0}, {6.0, -1.5, 0}}, false};
}

TEST(FateClassify, SixFatesOfThePaper)
{
    struct Case {
        Path path;
        std::string ended_by;
        Fate expected;
    };
    const Case cases[] = {
        {partial_burying(), "rest", Fate::PartialBurying},     {penetration(), "rest", Fate::Penetration},
        {subsurface_glide(), "rest", Fate::SubsurfaceGlide},   {subsurface_rise(), "rest", Fate::SubsurfaceRise},
        {retained_ricochet(), "rest", Fate::RetainedRicochet}, {ricochet(), "left_domain", Fate::Ricochet}};
    for (const Case& c : cases) {
        const FateDecision d = classify(c.path, c.ended_by);
        EXPECT_EQ(d.fate, c.expected) << to_string(c.expected) << " got " << to_string(d.fate);
        EXPECT_EQ(d.classification().label, to_string(c.expected));
        EXPECT_GE(d.margin, 0.7) << to_string(c.expected) << " " << d.nearest_boundary;  // clear members
        EXPECT_EQ(d.features.left_surface, c.expected == Fate::Ricochet);
        if (c.expected != Fate::Ricochet) {
            EXPECT_EQ(d.features.exit_upward_speed_m_s, 0.0);
        }
    }
}

TEST(FateClassify, FeaturesOfThePenetrationPath)
{
    const FateDecision d = classify(penetration());
    const double dp = 2 * kRadius;
    // Contact centre at depth -R; the path ends 1.9 D_p lower and 1.2 D_p downrange.
    EXPECT_NEAR(d.features.final_depth_center_m, -kRadius + 1.9 * dp, 1e-12);
    EXPECT_NEAR(d.features.final_depth_top_m, 1.9 * dp - dp, 1e-12);
    EXPECT_NEAR(d.features.max_depth_center_m, d.features.final_depth_center_m, 1e-15);
    EXPECT_NEAR(d.features.rise_after_deepest_m, 0.0, 1e-15);
    EXPECT_NEAR(d.features.horizontal_travel_m, 1.2 * dp, 1e-12);
    EXPECT_NEAR(d.features.max_bottom_elevation_m, 0.0, 1e-15);  // at the contact sample
    // Nearest boundary: 0.8 D_p more travel would make it a glide (scale 0.5 D_p).
    EXPECT_EQ(d.nearest_boundary, "penetration|subsurface_glide");
    EXPECT_NEAR(d.margin, 0.8 / 0.5, 1e-9);
    const Classification c = d.classification();
    EXPECT_NEAR(feature(c, "horizontal_travel_over_dp"), 1.2, 1e-9);
    EXPECT_NEAR(feature(c, "final_depth_top_over_dp"), 0.9, 1e-9);
    EXPECT_EQ(feature(c, "left_surface"), 0.0);
}

TEST(FateClassify, DeltasAreFinalMinusContactPosition)
{
    Path p{45, {{3.0, 1.0, 0.5}}};
    const Trajectory t = make_trajectory(p);
    const FateDecision d = classify_fate(t, kRadius, "rest");
    const double dp = 2 * kRadius;
    const std::size_t k0 = t.first_contact(kRadius);
    EXPECT_EQ(d.features.contact_index, k0);
    EXPECT_EQ(d.features.contact_time_s, t.time_s[k0]);
    EXPECT_NEAR(t.position_m(1, static_cast<Eigen::Index>(k0)), -kRadius, 1e-15);  // the contact vertex
    EXPECT_NEAR(d.features.delta_x_m, 3.0 * dp, 1e-15);
    EXPECT_NEAR(d.features.delta_y_m, 1.0 * dp, 1e-15);
    EXPECT_NEAR(d.features.delta_z_m, 0.5 * dp, 1e-15);
    EXPECT_NEAR(d.features.horizontal_travel_m, std::hypot(3.0, 0.5) * dp, 1e-15);
    const Classification c = d.classification();
    EXPECT_NEAR(feature(c, "delta_x_over_dp"), 3.0, 1e-12);
    EXPECT_NEAR(feature(c, "delta_y_over_dp"), 1.0, 1e-12);
    EXPECT_NEAR(feature(c, "delta_z_over_dp"), 0.5, 1e-12);
    // Deltas depend on the end points only: a detour in between changes nothing.
    Path detour{45, {{1.0, 2.0, -1.0}, {3.0, 1.0, 0.5}}};
    const FateDecision e = classify(detour);
    EXPECT_NEAR(e.features.delta_x_m, d.features.delta_x_m, 1e-15);
    EXPECT_NEAR(e.features.delta_y_m, d.features.delta_y_m, 1e-15);
    EXPECT_NEAR(e.features.delta_z_m, d.features.delta_z_m, 1e-15);
    EXPECT_NEAR(e.features.rise_after_deepest_m, 1.0 * dp, 1e-15);
}

TEST(FateClassify, NoContactIsNone)
{
    Trajectory t;
    const int n = 50;
    t.time_s.resize(n);
    t.position_m.resize(3, n);
    t.velocity_m_s.setZero(3, n);
    t.angular_velocity_rad_s.setZero(3, n);
    for (int k = 0; k < n; ++k) {
        t.time_s[k] = 1e-3 * k;
        t.position_m.col(k) << 1e-3 * k, -kRadius - 1e-4, 0.0;  // skims 0.1 mm above the surface
    }
    const FateDecision d = classify_fate(t, kRadius, "time_cap");
    EXPECT_EQ(d.fate, Fate::None);
    EXPECT_EQ(d.margin, 0.0);
    EXPECT_EQ(d.classification().label, "none");
    EXPECT_TRUE(d.nearest_boundary.empty());
    EXPECT_NE(fate_report(d).to_json().find("\"fate\": \"none\""), std::string::npos);
    EXPECT_EQ(classify_fate(Trajectory{}, kRadius, "rest").fate, Fate::None);
    // The same path 0.2 mm lower touches.
    t.position_m.row(1).array() += 2e-4;
    EXPECT_NE(classify_fate(t, kRadius, "time_cap").fate, Fate::None);
}

TEST(FateClassify, RicochetFromEndedByWhileStillLow)
{
    // Skims at shallow depth for 4 D_p; the last samples are still in the bed.
    const Path p{15, {{1.0, 0.3, 0}, {5.0, 0.3, 0}}, false};
    const FateDecision rest = classify(p, "rest");
    EXPECT_EQ(rest.fate, Fate::RetainedRicochet);  // migrated along the surface, never under
    EXPECT_FALSE(rest.features.left_surface);
    for (const char* why : {"left_domain", "rebounding"}) {
        const FateDecision d = classify(p, why);
        EXPECT_EQ(d.fate, Fate::Ricochet) << why;
        EXPECT_TRUE(d.features.left_surface);
        EXPECT_LE(d.features.max_bottom_elevation_m, 0.0);  // never above the surface (0 at contact)
        EXPECT_EQ(d.margin, FateThresholds{}.ended_by_margin);
        EXPECT_TRUE(d.nearest_boundary.empty());
        EXPECT_EQ(d.features.exit_upward_speed_m_s, 0.0);  // moving level at the end
    }
    // time_cap and "" (not recorded) are no evidence of leaving.
    EXPECT_EQ(classify(p, "time_cap").fate, Fate::RetainedRicochet);
    EXPECT_EQ(classify(p, "").fate, Fate::RetainedRicochet);
}

TEST(FateClassify, RicochetExitSpeedAndMargin)
{
    const Path p = ricochet();
    // Climbs along (5, -1.8) D_p at 1 m/s: -v_y = 1.8 / |(5, 1.8)|.
    const double climb = 1.8 / std::hypot(5.0, 1.8) * kSpeed;
    for (const char* why : {"left_domain", "rest", "time_cap"}) {
        const FateDecision d = classify(p, why);
        EXPECT_EQ(d.fate, Fate::Ricochet) << why;  // by height: the bottom ends 1.5 D_p above the surface
        EXPECT_NEAR(d.features.max_bottom_elevation_m, 1.5 * 2 * kRadius, 1e-12);
        EXPECT_NEAR(d.features.exit_upward_speed_m_s, climb, 1e-12);
        EXPECT_NEAR(d.margin, (1.5 - 0.5) / 0.25, 1e-9);  // height test, also when ended_by says so
    }
    // Without recorded velocities the exit speed comes from the positions.
    Trajectory t = make_trajectory(p);
    t.velocity_m_s.resize(3, 0);
    EXPECT_NEAR(classify_fate(t, kRadius, "rest").features.exit_upward_speed_m_s, climb, 1e-9);
}

// One sweep: `make(e)` builds a path whose swept feature is threshold + e (in D_p); below the
// threshold the fate is `below`, above it `above`, the margin |e| / scale.
template <class Make>
void sweep(const char* name, Make make, double scale_dp, Fate below, Fate above, bool tie_goes_above = false)
{
    for (double e : {-0.2, -0.05, -1e-3, -1e-6, 1e-6, 1e-3, 0.05, 0.2}) {
        const FateDecision d = classify(make(e));
        EXPECT_EQ(d.fate, e < 0 ? below : above) << name << " e = " << e << ": " << to_string(d.fate);
        EXPECT_GT(d.margin, 0.0) << name << " e = " << e;
        EXPECT_NEAR(d.margin, std::abs(e) / scale_dp, 1e-8) << name << " e = " << e << " " << d.nearest_boundary;
        const std::string boundary =
            e < 0 ? to_string(below) + "|" + to_string(above) : to_string(above) + "|" + to_string(below);
        EXPECT_EQ(d.nearest_boundary, boundary) << name << " e = " << e;
    }
    if (tie_goes_above) {
        const FateDecision d = classify(make(0.0));
        EXPECT_EQ(d.fate, above) << name << " at the threshold";
        EXPECT_EQ(d.margin, 0.0) << name;
    }
}

TEST(FateBoundary, TravelSeparatesPenetrationFromGlide)
{
    const FateThresholds th;
    ASSERT_EQ(th.travel_dp, 2.0);
    // Straight in at 60 deg, ending 1.5 D_p lower (top 1 D_p under) and 2 D_p + e downrange.
    sweep(
        "travel",
        [&](double e) {
            return Path{60, {{th.travel_dp + e, 1.5, 0}}};
        },
        th.travel_scale_dp, Fate::Penetration, Fate::SubsurfaceGlide, true);
}

TEST(FateBoundary, FinalTopSeparatesPartialBuryingFromPenetration)
{
    const FateThresholds th;
    ASSERT_EQ(th.submerged_top_dp, 0.1);
    // Nearly vertical; the final top depth (centre depth - R) is 0.1 D_p + e.
    sweep(
        "final top",
        [&](double e) {
            return Path{80, {{0.1, 1.0 + th.submerged_top_dp + e, 0}}};
        },
        th.depth_scale_dp, Fate::PartialBurying, Fate::Penetration);
}

TEST(FateBoundary, DeepestTopSeparatesShallowFromSubmergedMigration)
{
    const FateThresholds th;
    // Migrates 4 D_p without rising: the deepest (= final) top is 0.1 D_p + e.
    sweep(
        "deepest top, no rise",
        [&](double e) {
            return Path{30, {{4.0, 1.0 + th.submerged_top_dp + e, 0}}};
        },
        th.depth_scale_dp, Fate::RetainedRicochet, Fate::SubsurfaceGlide);
    // Migrates and climbs 0.8 D_p after the deepest point, whose top is 0.1 D_p + e.
    sweep(
        "deepest top, rising",
        [&](double e) {
            const double q = 1.0 + th.submerged_top_dp + e;
            return Path{15, {{1.5, q, 0}, {4.5, q - 0.8, 0}}};
        },
        th.depth_scale_dp, Fate::RetainedRicochet, Fate::SubsurfaceRise);
}

TEST(FateBoundary, RiseSeparatesGlideFromRise)
{
    const FateThresholds th;
    ASSERT_EQ(th.rise_dp, 0.5);
    // Deepest centre 1.5 D_p under, then climbs 0.5 D_p + e while moving 3.5 D_p.
    sweep(
        "rise",
        [&](double e) {
            return Path{30, {{1.5, 2.0, 0}, {5.0, 2.0 - th.rise_dp - e, 0}}};
        },
        th.rise_scale_dp, Fate::SubsurfaceGlide, Fate::SubsurfaceRise);
}

TEST(FateBoundary, TravelSeparatesPartialBuryingFromRetainedRicochet)
{
    const FateThresholds th;
    ASSERT_EQ(th.travel_dp, 2.0);
    // Shallow all the way (the top 0.7 D_p above the surface at the end), ending 2 D_p + e downrange:
    // a projectile that stays near the impact point is partly buried, one that ran along the surface
    // and stopped there is retained.
    sweep(
        "shallow travel",
        [&](double e) {
            return Path{15, {{th.travel_dp + e, 0.3, 0}}};
        },
        th.travel_scale_dp, Fate::PartialBurying, Fate::RetainedRicochet, true);
}

TEST(FateClassify, ASkimAlongTheSurfaceWithoutAClimbIsARetainedRicochet)
{
    // Shaped after fig4e_retained_ricochet.toml as run here (alpha 15 deg, 3 m/s): the centre sinks
    // to 0.05 D_p above the undisturbed surface and skims there for 8 D_p, neither climbing nor
    // diving, and stops against the grains it pushed ahead (README, "The paper's example cases").
    const FateDecision d = classify(Path{15, {{0.5, 0.45, 0}, {8.5, 0.45, 0}}});
    EXPECT_EQ(d.fate, Fate::RetainedRicochet) << to_string(d.fate);
    EXPECT_NEAR(d.features.rise_after_deepest_m, 0.0, 1e-12);
    EXPECT_NEAR(d.features.horizontal_travel_m, 8.5 * 2 * kRadius, 1e-12);
    // Nearest: the clearance (its bottom stays at the surface, 0.5 D_p under the ricochet's 0.5).
    EXPECT_EQ(d.nearest_boundary, "retained_ricochet|ricochet");
    EXPECT_NEAR(d.margin, 0.5 / 0.25, 1e-9);
    // The same skim cut short at 1.5 D_p stays near the impact point: partial burying.
    EXPECT_EQ(classify(Path{15, {{0.5, 0.45, 0}, {1.5, 0.45, 0}}}).fate, Fate::PartialBurying);
}

TEST(FateBoundary, ClearanceSeparatesRetainedRicochetFromRicochet)
{
    const FateThresholds th;
    ASSERT_EQ(th.leave_clearance_dp, 0.5);
    // Shallow dip, a hop whose bottom peaks 0.5 D_p + e above the surface, lands and stops there.
    sweep(
        "clearance",
        [&](double e) {
            return Path{15, {{1.0, 0.45, 0}, {3.0, -th.leave_clearance_dp - e, 0}, {5.0, 0.0, 0}}};
        },
        th.clearance_scale_dp, Fate::RetainedRicochet, Fate::Ricochet);
    // Only the hop tells them apart: the run ended at rest, and the ricochet lands 5 D_p downrange.
    const FateDecision hop = classify(Path{15, {{1.0, 0.45, 0}, {3.0, -0.7, 0}, {5.0, 0.0, 0}}});
    EXPECT_TRUE(hop.features.left_surface);
    EXPECT_NEAR(hop.features.final_depth_center_m, -kRadius, 1e-12);
}

TEST(FateBoundary, ThresholdsAreInUnitsOfTheDiameter)
{
    // The same shapes with a 10 mm projectile: same fates, same margins.
    for (Path p : {partial_burying(), penetration(), subsurface_glide(), subsurface_rise(), retained_ricochet()}) {
        const FateDecision big = classify(p);
        p.radius_m = 0.005;
        const FateDecision small = classify(p);
        EXPECT_EQ(small.fate, big.fate);
        EXPECT_NEAR(small.margin, big.margin, 1e-9);
        EXPECT_EQ(small.nearest_boundary, big.nearest_boundary);
    }
    // Moving a threshold moves the boundary: with travel 1 D_p the penetration path is a glide.
    FateThresholds th;
    th.travel_dp = 1.0;
    EXPECT_EQ(classify_fate(make_trajectory(penetration()), kRadius, "rest", th).fate, Fate::SubsurfaceGlide);
}

TEST(FateClassify, RejectsBadInput)
{
    const Trajectory t = make_trajectory(penetration());
    EXPECT_THROW(classify_fate(t, 0.0, "rest"), InputError);
    EXPECT_THROW(classify_fate(t, -kRadius, "rest"), InputError);
    EXPECT_THROW(classify_fate(t, NAN, "rest"), InputError);
    EXPECT_THROW(classify_fate(t, kRadius, "stopped"), InputError);
    Trajectory bad = t;
    bad.time_s.pop_back();
    EXPECT_THROW(classify_fate(bad, kRadius, "rest"), InputError);
}

TEST(FateReport, KeysAndValues)
{
    const FateDecision d = classify(subsurface_rise());
    const Report r = fate_report(d);
    auto number = [&](const std::string& key) {
        for (const auto& [k, v] : r.entries())
            if (k == key) return std::get<double>(v);
        ADD_FAILURE() << "no key " << key;
        return double(NAN);
    };
    EXPECT_NE(r.to_json().find("\"fate\": \"subsurface_rise\""), std::string::npos);
    EXPECT_NEAR(number("delta_x_over_dp"), 4.5, 1e-9);
    EXPECT_NEAR(number("delta_x_m"), 4.5 * 2 * kRadius, 1e-12);
    EXPECT_NEAR(number("delta_y_over_dp"), 0.5, 1e-9);
    EXPECT_NEAR(number("rise_after_deepest_over_dp"), 0.9, 1e-9);
    EXPECT_NEAR(number("max_depth_top_over_dp"), 0.4, 1e-9);
    EXPECT_NEAR(number("projectile_diameter_m"), 2 * kRadius, 1e-15);
    EXPECT_EQ(number("fate_margin"), d.margin);
    EXPECT_EQ(number("exit_upward_speed_m_s"), 0.0);
    for (const char* key : {"final_depth_center_m", "final_depth_top_m", "horizontal_travel_m", "delta_z_over_dp",
                            "contact_time_s", "ended_by", "nearest_boundary", "left_surface"})
        EXPECT_NE(r.to_json().find(std::string("\"") + key + "\""), std::string::npos) << key;
}

TEST(FateNames, EveryFateHasItsName)
{
    EXPECT_EQ(to_string(Fate::None), "none");
    EXPECT_EQ(to_string(Fate::PartialBurying), "partial_burying");
    EXPECT_EQ(to_string(Fate::Penetration), "penetration");
    EXPECT_EQ(to_string(Fate::SubsurfaceGlide), "subsurface_glide");
    EXPECT_EQ(to_string(Fate::SubsurfaceRise), "subsurface_rise");
    EXPECT_EQ(to_string(Fate::RetainedRicochet), "retained_ricochet");
    EXPECT_EQ(to_string(Fate::Ricochet), "ricochet");
}

}  // namespace
}  // namespace cratersim::morphology
