// SPDX-License-Identifier: MIT
// Crater metrics against analytic bowls of every class (2 % at the default resolution), and the
// degenerate maps: flat, a tiny dent, a crater at the map edge or against a wall, several pits.
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "morphology/analyze.h"
#include "morphology/crater.h"
#include "morphology/detail/polygon.h"
#include "morphology/elevation.h"
#include "morphology/synthetic.h"

namespace cratersim::morphology {
namespace {

constexpr double kD = 2.5e-3;  // grain diameter, m (the paper's mean)

CraterMeasurement measure(ElevationMap map, CraterOptions o = {})
{
    const ReferenceLevel level = measure_reference_level(map);
    EXPECT_TRUE(level.valid) << level.message;
    level_map(map, level);
    o.grain_diameter_m = kD;
    return measure_crater(map, o);
}

struct NamedShape {
    std::string name;
    OutlineShape shape;
};

std::vector<NamedShape> shapes()
{
    OutlineShape circle, ellipse, drop, tadpole, blend;
    ellipse.q = 0.6;
    drop.family = OutlineFamily::Drop, drop.q = 0.8, drop.m = 1.0;
    tadpole.family = OutlineFamily::Tadpole;
    blend.family = OutlineFamily::Blend, blend.q = 0.8, blend.lambda = 0.55;
    return {{"circle", circle}, {"ellipse", ellipse}, {"drop", drop}, {"tadpole", tadpole}, {"blend", blend}};
}

// Relative error with a floor (STYLE.md): |a - b| / max(|b|, floor).
double rel(double a, double b, double floor = 1e-12) { return std::abs(a - b) / std::max(std::abs(b), floor); }

TEST(CraterMetrics, MatchAnalyticShapesWithinTwoPercent)
{
    for (const auto& s : shapes()) {
        for (const double rot : {0.0, 0.4, 2.0}) {
            SyntheticCrater c;
            c.shape = s.shape;
            c.rotation_rad = rot;
            c.centre_x_m = 1.3e-3, c.centre_z_m = -0.7e-3;
            const CraterMeasurement got = measure(render_synthetic(c));
            ASSERT_EQ(got.status, CraterStatus::Found) << s.name << ": " << got.message;
            const CraterMetrics& m = got.metrics;
            const AnalyticMetrics a = analytic_metrics(c, m.threshold_m);
            const std::string what = s.name + " rotated " + std::to_string(rot);
            EXPECT_LT(rel(m.area_m2, a.area_m2), 0.02) << what << " area " << m.area_m2 << " vs " << a.area_m2;
            EXPECT_LT(rel(m.perimeter_m, a.perimeter_m), 0.02)
                << what << " perimeter " << m.perimeter_m << " vs " << a.perimeter_m;
            EXPECT_LT(rel(m.d_eq_m, a.d_eq_m), 0.02) << what << " d_eq";
            EXPECT_LT(rel(m.l_x_m, a.l_x_m), 0.02) << what << " l_x " << m.l_x_m << " vs " << a.l_x_m;
            EXPECT_LT(rel(m.l_z_m, a.l_z_m), 0.02) << what << " l_z " << m.l_z_m << " vs " << a.l_z_m;
            EXPECT_LT(rel(m.max_depth_m, a.max_depth_m), 0.02) << what << " depth";
            EXPECT_LT(rel(m.volume_m3, a.volume_m3), 0.02)
                << what << " volume " << m.volume_m3 << " vs " << a.volume_m3;
            EXPECT_LT(rel(m.semi_major_m, a.semi_major_m), 0.02) << what << " semi-major";
            EXPECT_LT(rel(m.semi_minor_m, a.semi_minor_m), 0.02) << what << " semi-minor";
            EXPECT_LT(std::hypot(m.centroid_x_m - a.centroid_x_m, m.centroid_z_m - a.centroid_z_m),
                      0.02 * a.semi_minor_m);
            EXPECT_LT(rel(m.rim_height_m, a.rim_height_m), 0.05) << what << " rim " << m.rim_height_m;
            EXPECT_TRUE(m.outline_simple) << what;
            EXPECT_FALSE(m.touches_map_edge);
            EXPECT_FALSE(m.touches_no_data);
            EXPECT_EQ(m.pit_count, 1);
            EXPECT_NEAR(m.d_eq_m, 4 * m.area_m2 / m.perimeter_m, 1e-12);
            EXPECT_LT(rel(m.d_area_m, std::sqrt(4 * a.area_m2 / M_PI)), 0.01) << what << " d_area";
            EXPECT_LE(m.d_eq_m, m.d_area_m * (1 + 1e-12)) << what;  // isoperimetric inequality
            // A smooth outline: the grain-scale outline is the same, but where the shape itself is
            // thin at the grain scale, which the averaging rounds off: the tadpole's tail (2.7 d wide,
            // tapering to its tip; the blend's is half of it) comes out up to 5 % shorter.
            const bool thin_tail = s.name == "tadpole" || s.name == "blend";
            EXPECT_LT(rel(m.d_eq_smooth_m, a.d_eq_m), thin_tail ? 0.06 : 0.02)
                << what << " d_eq_smooth " << m.d_eq_smooth_m << " vs " << a.d_eq_m;
            EXPECT_GE(m.d_eq_smooth_m, a.d_eq_m * 0.99) << what;  // never longer than the outline
        }
    }
}

/// A circle of radius R with n vertices and, optionally, `lobes` radial wiggles of amplitude `a`.
detail::Polygon wiggly_circle(double radius, int lobes, double a, int n = 4000)
{
    detail::Polygon p;
    for (int k = 0; k < n; ++k) {
        const double t = 2 * M_PI * k / n, r = radius + a * std::sin(lobes * t);
        p.push_back({r * std::cos(t), r * std::sin(t)});
    }
    return p;
}

TEST(SmoothedPerimeter, KeepsACircleAndRemovesGrainScaleWiggles)
{
    const double R = 0.02, window = kD;
    // A smooth circle: shrunk by sinc^2(x), x = window / 2R (the window rounded to whole arc steps,
    // at most 1/16 longer), 1 - x^2 / 3 = 0.9987 only.
    const double x = window / (2 * R), shrunk = detail::smoothed_perimeter(wiggly_circle(R, 0, 0), window);
    EXPECT_LT(shrunk, 2 * M_PI * R * (1 - x * x / 3));
    EXPECT_GT(shrunk, 2 * M_PI * R * (1 - std::pow(17.0 / 16 * x, 2) / 3 - 1e-5));
    // Wiggles of one grain's wavelength (50 lobes on 126 mm), 0.3 mm deep: the raw length is 13 %
    // longer, the smoothed one is the circle's.
    const detail::Polygon w = wiggly_circle(R, 50, 3e-4);
    EXPECT_GT(detail::polygon_perimeter(w), 1.12 * 2 * M_PI * R);
    EXPECT_LT(rel(detail::smoothed_perimeter(w, window), 2 * M_PI * R), 0.005);
    // Half a grain's wavelength too; a shape larger than the window is kept (a 3-lobed outline).
    EXPECT_LT(rel(detail::smoothed_perimeter(wiggly_circle(R, 100, 2e-4), window), 2 * M_PI * R), 0.005);
    const detail::Polygon big = wiggly_circle(R, 3, 4e-3);
    EXPECT_LT(rel(detail::smoothed_perimeter(big, window), detail::polygon_perimeter(big)), 0.005);
    // No window, or a degenerate polygon: the raw length.
    EXPECT_EQ(detail::smoothed_perimeter(w, 0.0), detail::polygon_perimeter(w));
    EXPECT_EQ(detail::smoothed_perimeter({{0, 0}, {1, 0}}, window), 2.0);
}

TEST(CraterMetrics, GrainFieldCircleHasSmoothDeqWithinFivePercentOfDarea)
{
    // A bed of grains (d 2.1-2.9 mm, jittered hexagonal layers) with a spherical bowl 40 mm across
    // and 10 mm deep dug out: the outline of its grain-field map wiggles at the grain scale.
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<Eigen::Vector3d> x;
    std::vector<double> r;
    const double half = 0.05, bowl_r = (0.02 * 0.02 + 0.01 * 0.01) / (2 * 0.01);  // sphere through rim and floor
    const Eigen::Vector3d bowl_c(0, 0.01 - bowl_r, 0);  // y down: the bowl's floor at y = 10 mm
    for (int layer = 0; layer < 8; ++layer)
        for (double zz = -half; zz <= half; zz += kD * std::sqrt(0.75))
            for (double xx = -half; xx <= half; xx += kD) {
                const double row_shift = std::fmod(std::round(zz / (kD * std::sqrt(0.75))), 2.0) * 0.5 * kD;
                const Eigen::Vector3d c(xx + row_shift + 0.2 * kD * u(rng), layer * 0.82 * kD + 0.15 * kD * u(rng),
                                        zz + 0.2 * kD * u(rng));
                if ((c - bowl_c).norm() < bowl_r) continue;
                x.push_back(c);
                r.push_back(0.5 * kD * (1.0 + 0.16 * u(rng)));
            }
    GrainField f;
    f.resize(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
        f.position_m.col(static_cast<Eigen::Index>(i)) = x[i];
        f.radius_m[static_cast<Eigen::Index>(i)] = r[i];
    }
    f.material_names = {"sand"};
    const CraterAnalysis a = analyze(f);
    ASSERT_EQ(a.crater.status, CraterStatus::Found) << a.crater.message;
    const CraterMetrics& m = a.crater.metrics;
    EXPECT_LT(m.d_eq_m, 0.85 * m.d_area_m) << "the raw outline's grain wiggles";
    EXPECT_LT(rel(m.d_eq_smooth_m, m.d_area_m), 0.05) << m.d_eq_smooth_m << " vs " << m.d_area_m;
    EXPECT_GT(m.perimeter_m, m.perimeter_smooth_m);
}

TEST(CraterMetrics, CircleEllipseInvariants)
{
    SyntheticCrater c;
    c.shape.q = 0.5;
    c.rotation_rad = 0.3;
    const CraterMetrics m = measure(render_synthetic(c)).metrics;
    EXPECT_NEAR(m.orientation_rad, 0.3, 0.01);
    EXPECT_NEAR(m.ellipticity, 2.0, 0.03);
    EXPECT_NEAR(m.eccentricity, std::sqrt(0.75), 0.01);
    // Hu's first invariant of a uniform ellipse: (a^2 + b^2) / (4 pi a b).
    EXPECT_NEAR(m.hu_moments[0], (1 + 0.25) / (4 * M_PI * 0.5), 0.01 * 0.2);
    // The width profile of an ellipse peaks at its middle with the minor axis.
    ASSERT_EQ(m.profile.width_m.size(), 48u);
    EXPECT_NEAR(m.profile.width_m[24], 2 * m.semi_minor_m, 0.03 * m.semi_minor_m);
    EXPECT_LT(m.profile.width_m.front(), 0.4 * m.profile.width_m[24]);
}

ElevationMap flat_map(int n = 120)
{
    ElevationMap m;
    m.rows = m.cols = n;
    m.cell_size_m = kD / 4;
    m.origin_x_m = m.origin_z_m = -0.5 * n * m.cell_size_m;
    m.elevation_m.assign(static_cast<std::size_t>(n) * n, 0.0f);
    return m;
}

void dig(ElevationMap& m, double x, double z, double radius, double depth)
{
    for (int r = 0; r < m.rows; ++r)
        for (int c = 0; c < m.cols; ++c) {
            const PlanePoint p = cell_centre(m, r, c);
            const double rho2 = (std::pow(p.x_m - x, 2) + std::pow(p.z_m - z, 2)) / (radius * radius);
            if (rho2 < 1)
                m.elevation_m[static_cast<std::size_t>(r) * m.cols + c] -= static_cast<float>(depth * (1 - rho2));
        }
}

TEST(CraterDegenerate, FlatMapAndTinyDentHaveNoCrater)
{
    CraterMeasurement flat = measure(flat_map());
    EXPECT_EQ(flat.status, CraterStatus::NoCrater);
    EXPECT_FALSE(flat.message.empty());
    ElevationMap dent = flat_map();
    dig(dent, 0, 0, 1.5e-3, 3e-3);  // deeper than the threshold, smaller than pi d^2
    const CraterMeasurement got = measure(dent);
    EXPECT_EQ(got.status, CraterStatus::NoCrater) << got.message;
}

TEST(CraterRimEjecta, RimBandAndConnectedEjectaOnly)
{
    ElevationMap m = flat_map(200);
    dig(m, 0, 0, 12e-3, 8e-3);
    for (int r = 0; r < m.rows; ++r)
        for (int c = 0; c < m.cols; ++c) {
            const PlanePoint p = cell_centre(m, r, c);
            const double rho = std::hypot(p.x_m, p.z_m);
            float& v = m.elevation_m[static_cast<std::size_t>(r) * m.cols + c];
            if (rho >= 12e-3 && rho < 16e-3) v = 3e-3f;  // rim
            if (p.x_m >= 16e-3 && p.x_m < 40e-3 && std::abs(p.z_m) < 4e-3) v = 2e-3f;  // ejecta ray
            if (std::hypot(p.x_m + 45e-3, p.z_m + 45e-3) < 3e-3) v = 2e-3f;  // unrelated mound
        }
    const CraterMeasurement got = measure(m);
    ASSERT_EQ(got.status, CraterStatus::Found);
    const CraterMetrics& k = got.metrics;
    EXPECT_NEAR(k.rim_height_m, 3e-3, 1e-6);
    EXPECT_GT(k.rim_area_m2, 0.5 * M_PI * (16e-3 * 16e-3 - 12.5e-3 * 12.5e-3));
    // The ray beyond the band (about 16 mm + ... to 40 mm), not the mound at 64 mm.
    EXPECT_GT(k.ejecta_area_m2, 0.5 * 8e-3 * (40e-3 - 12e-3 - k.rim_band_m));
    EXPECT_LT(k.ejecta_area_m2, 8e-3 * 24e-3);
    EXPECT_NEAR(k.ejecta_extent_m, 40e-3, 1.5e-3);
    EXPECT_NEAR(k.ejecta_volume_m3, 2e-3 * k.ejecta_area_m2, 1e-12);
}

TEST(CraterDegenerate, AllNoData)
{
    ElevationMap m = flat_map();
    for (float& v : m.elevation_m) v = std::nanf("");
    CraterOptions o;
    o.grain_diameter_m = kD;
    EXPECT_EQ(measure_crater(m, o).status, CraterStatus::NoData);
    EXPECT_EQ(measure_crater(ElevationMap{}, o).status, CraterStatus::NoData);
}

TEST(CraterDegenerate, EdgeWallAndSeveralPits)
{
    ElevationMap edge = flat_map();
    dig(edge, edge.origin_x_m + 2e-3, 0, 12e-3, 8e-3);
    CraterMeasurement got = measure(edge);
    ASSERT_EQ(got.status, CraterStatus::Found);
    EXPECT_TRUE(got.metrics.touches_map_edge);

    ElevationMap wall = flat_map();
    for (int r = 0; r < wall.rows; ++r)
        for (int c = 0; c < 15; ++c) wall.elevation_m[static_cast<std::size_t>(r) * wall.cols + c] = std::nanf("");
    dig(wall, wall.origin_x_m + 20 * wall.cell_size_m, 0, 12e-3, 8e-3);
    got = measure(wall);
    ASSERT_EQ(got.status, CraterStatus::Found);
    EXPECT_TRUE(got.metrics.touches_no_data);
    EXPECT_FALSE(got.metrics.touches_map_edge);

    ElevationMap pits = flat_map(160);
    dig(pits, -0.03, 0, 6e-3, 5e-3);
    dig(pits, 0.012, 0.004, 7e-3, 5e-3);  // nearest to the impact point (the centre)
    dig(pits, 0.03, -0.03, 6e-3, 5e-3);
    got = measure(pits);
    ASSERT_EQ(got.status, CraterStatus::Found);
    EXPECT_EQ(got.metrics.pit_count, 3);
    EXPECT_NEAR(got.metrics.centroid_x_m, 0.012, 1e-3);
    CraterOptions at;
    at.impact_point = PlanePoint{0.03, -0.03};
    got = measure(pits, at);
    EXPECT_NEAR(got.metrics.centroid_z_m, -0.03, 1e-3);
}

TEST(CraterWallBand, ALowBandAlongTheWallDoesNotCarryTheRegionAroundTheContainer)
{
    // A grain-field map of a cylinder (no-data outside R = 70 mm) whose surface dips by 0.7 d in
    // the grain or so along the wall (looser packing there: below the d/2 threshold), and a crater
    // 24 mm across that reaches the wall. The region takes the crater and the band where it meets
    // it, not the band around the container (which alone is 2 pi R d ~ 4 times the crater's area);
    // the crater is flagged as touching no-data. Away from the wall nothing changes.
    for (const bool at_wall : {true, false}) {
        ElevationMap m = flat_map(240);
        const double wall = 0.07;
        for (int r = 0; r < m.rows; ++r)
            for (int c = 0; c < m.cols; ++c) {
                const PlanePoint p = cell_centre(m, r, c);
                const double rho = std::hypot(p.x_m, p.z_m);
                float& v = m.elevation_m[static_cast<std::size_t>(r) * m.cols + c];
                if (rho > wall) v = std::nanf("");
                else if (rho > wall - kD) v = static_cast<float>(-0.7 * kD);
            }
        const double x = at_wall ? wall - 0.012 : 0.0;
        dig(m, x, 0, 0.012, 8e-3);
        const CraterMeasurement got = measure(m);
        ASSERT_EQ(got.status, CraterStatus::Found) << got.message;
        const double disk = M_PI * 0.012 * 0.012 * (1 - 0.5 * kD / 8e-3);  // the bowl cut at d/2
        if (at_wall) {
            EXPECT_TRUE(got.metrics.touches_no_data);
            EXPECT_LT(got.metrics.area_m2, 1.25 * disk) << "the band around the wall joined the crater";
            EXPECT_GT(got.metrics.area_m2, 0.9 * disk);
            EXPECT_LT(got.metrics.l_z_m, 0.035);
        } else {
            EXPECT_FALSE(got.metrics.touches_no_data);
            EXPECT_NEAR(got.metrics.area_m2 / disk, 1.0, 0.02);
        }
    }
}

TEST(CraterRimCrest, CircleAndEllipseFittedToTheAnalyticCrest)
{
    // The synthetic rim's crest lies at (1 + w) R(theta) (w = 0.12), H_rim above the level.
    SyntheticCrater c;
    c.centre_x_m = 2e-3, c.centre_z_m = -1e-3;
    const double crest = 0.06 * 1.12;  // diameter of the circle's crest, m
    const CraterMetrics m = measure(render_synthetic(c)).metrics;
    EXPECT_EQ(m.rim_crest_sectors, 72);
    EXPECT_LT(rel(m.rim_crest_diameter_m, crest), 0.02) << m.rim_crest_diameter_m;
    EXPECT_LT(std::hypot(m.rim_crest_x_m - 2e-3, m.rim_crest_z_m + 1e-3), 0.5e-3);
    EXPECT_LT(rel(m.rim_ellipse_major_m / m.rim_ellipse_minor_m, 1.0), 0.02);
    EXPECT_LT(rel(m.rim_crest_height_m, c.rim_height_m), 0.05) << m.rim_crest_height_m;
    EXPECT_LT(rel(m.rim_to_floor_depth_m, c.rim_height_m + c.depth_m), 0.02) << m.rim_to_floor_depth_m;
    // An ellipse b/a = 0.6 turned by 0.4 rad: the crest's ellipse has its axes and angle.
    c.shape.q = 0.6;
    c.rotation_rad = 0.4;
    const CraterMetrics e = measure(render_synthetic(c)).metrics;
    EXPECT_LT(rel(e.rim_ellipse_major_m, crest), 0.03) << e.rim_ellipse_major_m;
    EXPECT_LT(rel(e.rim_ellipse_minor_m, 0.6 * crest), 0.03) << e.rim_ellipse_minor_m;
    EXPECT_NEAR(e.rim_ellipse_angle_rad, 0.4, 0.02);
    c.rotation_rad = -1.2;  // the angle's range is (-pi/2, pi/2]
    EXPECT_NEAR(measure(render_synthetic(c)).metrics.rim_ellipse_angle_rad, -1.2, 0.02);
    // A bowl with no rim: no crest to fit.
    ElevationMap flat = flat_map(160);
    dig(flat, 0, 0, 0.012, 0.008);
    const CraterMetrics none = measure(flat).metrics;
    EXPECT_LT(none.rim_crest_sectors, 24);
    EXPECT_EQ(none.rim_crest_diameter_m, 0.0);
}

}  // namespace
}  // namespace cratersim::morphology
