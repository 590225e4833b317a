// SPDX-License-Identifier: MIT
// Crater metrics against analytic bowls of every class (2 % at the default resolution), and the
// degenerate maps: flat, a tiny dent, a crater at the map edge or against a wall, several pits.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "morphology/crater.h"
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
        }
    }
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

}  // namespace
}  // namespace cratersim::morphology
