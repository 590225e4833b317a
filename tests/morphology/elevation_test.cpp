// SPDX-License-Identifier: MIT
// Top-surface rasterisation against single spheres (exact caps) and synthetic beds with a bowl, a
// rim and walls (the far-field reference level must not see them).
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "morphology/analyze.h"
#include "morphology/elevation.h"
#include "morphology/synthetic.h"

namespace cratersim::morphology {
namespace {

GrainField field_of(const std::vector<Eigen::Vector4d>& xyzr)
{
    GrainField f;
    f.resize(xyzr.size());
    for (std::size_t i = 0; i < xyzr.size(); ++i) {
        const auto c = static_cast<Eigen::Index>(i);
        f.position_m.col(c) = xyzr[i].head<3>();
        f.radius_m(c) = xyzr[i](3);
    }
    return f;
}

TEST(Rasterize, SingleSphereGivesItsCapExactly)
{
    const double r = 1.25e-3, y = 0.4e-3;  // centre 0.4 mm below the surface
    const GrainField f = field_of({{0.1e-3, y, -0.2e-3, r}});
    RasterOptions o;
    o.cell_size_m = 0.2e-3;
    o.x_min_m = -2e-3, o.x_max_m = 2e-3, o.z_min_m = -2e-3, o.z_max_m = 2e-3;
    const ElevationMap m = rasterize_top_surface(f, o);
    ASSERT_EQ(m.cols, 20);
    ASSERT_EQ(m.rows, 20);
    EXPECT_EQ(m.reference_level_m, 0.0);
    int covered = 0;
    for (int row = 0; row < m.rows; ++row) {
        for (int col = 0; col < m.cols; ++col) {
            // Highest point of the sphere over the cell square: at the footprint point closest to its axis.
            const double x0 = m.origin_x_m + col * m.cell_size_m, z0 = m.origin_z_m + row * m.cell_size_m;
            const double dx = 0.1e-3 - std::clamp(0.1e-3, x0, x0 + m.cell_size_m);
            const double dz = -0.2e-3 - std::clamp(-0.2e-3, z0, z0 + m.cell_size_m);
            const double d2 = dx * dx + dz * dz;
            if (d2 > r * r) {
                EXPECT_TRUE(std::isnan(m.at(row, col))) << row << "," << col;  // no grain: no-data, not zero
            } else {
                ++covered;
                EXPECT_NEAR(m.at(row, col), -y + std::sqrt(r * r - d2), 1e-9);
            }
        }
    }
    EXPECT_GT(covered, 100);
    // The cell holding the sphere's axis has the sphere's top.
    const int col = static_cast<int>(std::floor((0.1e-3 - m.origin_x_m) / m.cell_size_m));
    const int row = static_cast<int>(std::floor((-0.2e-3 - m.origin_z_m) / m.cell_size_m));
    EXPECT_NEAR(m.at(row, col), -y + r, 1e-9);
}

TEST(Rasterize, DefaultCellIsAQuarterGrainAndHigherSphereWins)
{
    const GrainField f = field_of({{0, 0, 0, 1e-3}, {0.5e-3, -1e-3, 0, 1e-3}});
    const ElevationMap m = rasterize_top_surface(f);
    EXPECT_DOUBLE_EQ(m.cell_size_m, 0.5e-3);
    float top = -1;
    for (float v : m.elevation_m)
        if (!std::isnan(v)) top = std::max(top, v);
    EXPECT_NEAR(top, 2e-3, 1e-9);  // the second sphere's top: y = -1 mm, r = 1 mm
}

TEST(Rasterize, RejectsBadInput)
{
    EXPECT_THROW(rasterize_top_surface(GrainField{}), InputError);
    EXPECT_THROW(rasterize_top_surface(field_of({{0, 0, 0, -1e-3}})), InputError);
    RasterOptions tiny;
    tiny.cell_size_m = 1e-9;
    EXPECT_THROW(rasterize_top_surface(field_of({{0, 0, 0, 1e-3}, {0.2, 0, 0.2, 1e-3}}), tiny), InputError);
}

// A bed of `layers` simple-cubic layers of grains (d = 2.5 mm) inside a cylinder of radius `wall`,
// tops of the upper layer at elevation `top`. Grains above a paraboloid bowl (radius R, depth H) are
// removed; a rim of extra grains rests on the surface between R and 1.3 R; grains climb the wall.
GrainField bed(bool bowl, bool rim, bool wall_pile, double top = 1e-3)
{
    const double d = 2.5e-3, r = d / 2, wall = 0.06, R = 0.02, H = 0.008;
    std::vector<Eigen::Vector4d> g;
    const int n = static_cast<int>(wall / d);
    for (int layer = 0; layer < 6; ++layer) {
        const double y = -top + r + layer * d;  // y down: centre depth
        for (int i = -n; i <= n; ++i) {
            for (int k = -n; k <= n; ++k) {
                const double x = i * d, z = k * d, rho = std::hypot(x, z);
                if (rho + r > wall) continue;
                if (bowl && rho < R && y < H * (1 - rho * rho / (R * R))) continue;
                g.push_back({x, y, z, r});
            }
        }
    }
    const double y_top = -top + r;
    for (int i = -n; i <= n; ++i) {
        for (int k = -n; k <= n; ++k) {
            const double x = (i + 0.5) * d, z = (k + 0.5) * d, rho = std::hypot(x, z);
            if (rim && rho > R && rho < 1.3 * R) g.push_back({x, y_top - d * 0.8, z, r});
            if (wall_pile && rho + r < wall && rho > wall - 2 * d) g.push_back({x, y_top - d * 0.8, z, r});
        }
    }
    return field_of(g);
}

TEST(ReferenceLevel, FarFieldIgnoresBowlRimAndWalls)
{
    const double d = 2.5e-3;
    ElevationMap flat = rasterize_top_surface(bed(false, false, false));
    const ReferenceLevel flat_level = measure_reference_level(flat);
    ASSERT_TRUE(flat_level.valid) << flat_level.message;
    // Median of the caps of a flat square layer: within a quarter grain below the tops.
    EXPECT_LE(flat_level.level_m, 1e-3 + 1e-9);
    EXPECT_GT(flat_level.level_m, 1e-3 - 0.25 * d);

    ElevationMap crater = rasterize_top_surface(bed(true, true, true));
    const ReferenceLevel level = measure_reference_level(crater);
    ASSERT_TRUE(level.valid);
    EXPECT_NEAR(level.level_m, flat_level.level_m, 0.02 * d);
    EXPECT_GT(level.inner_radius_m, 0.02 * 1.3);  // outside the rim
    EXPECT_GT(level.cells, 1000);

    level_map(crater, level);
    EXPECT_NEAR(crater.reference_level_m, level.level_m, 1e-15);
    float lowest = 0;
    for (float v : crater.elevation_m)
        if (!std::isnan(v)) lowest = std::min(lowest, v);
    EXPECT_LT(lowest, -0.008 + d);  // the bowl floor, relative to the measured level
    EXPECT_GT(lowest, -0.008 - 2 * d);
    // Outside the container: no-data.
    EXPECT_TRUE(std::isnan(crater.at(0, 0)));
}

TEST(ReferenceLevel, AllNoDataIsReportedNotThrown)
{
    ElevationMap m;
    m.rows = m.cols = 10;
    m.cell_size_m = 1e-3;
    m.elevation_m.assign(100, std::nanf(""));
    const ReferenceLevel level = measure_reference_level(m);
    EXPECT_FALSE(level.valid);
    EXPECT_FALSE(level.message.empty());
    EXPECT_FALSE(measure_reference_level(ElevationMap{}).valid);
}

// A crater on a regional slope (2 %, a common pre-impact surface) in a map of unknown grain size
// (a planetary DEM): with a level, the slope inflates the far field's roughness, hence the depth
// threshold, and the crater shrinks; the robust plane removes the slope and the crater measures
// as on a level surface. On a level surface the plane changes nothing.
TEST(ReferenceLevel, PlaneFitRemovesARegionalSlope)
{
    SyntheticCrater c;  // 60 mm circle, 12 mm deep, a rim, d = 2.5 mm
    c.noise_m = 0.2 * c.grain_diameter_m;
    ElevationMap flat = render_synthetic(c);
    ElevationMap tilted = flat;
    for (int row = 0; row < tilted.rows; ++row)
        for (int col = 0; col < tilted.cols; ++col) {
            const PlanePoint q = cell_centre(tilted, row, col);
            tilted.elevation_m[static_cast<std::size_t>(row) * tilted.cols + col] +=
                static_cast<float>(0.02 * q.x_m - 0.005 * q.z_m);
        }
    AnalysisOptions level;  // no grain diameter: the threshold comes from the far field's roughness
    AnalysisOptions plane = level;
    plane.reference.fit_plane = true;
    const CraterAnalysis on_flat = analyze(flat, level);
    ASSERT_EQ(on_flat.crater.status, CraterStatus::Found);
    const double area = on_flat.crater.metrics.area_m2;

    const CraterAnalysis cut = analyze(tilted, level);
    ASSERT_EQ(cut.crater.status, CraterStatus::Found);
    EXPECT_LT(cut.crater.metrics.area_m2, 0.95 * area);  // what the slope costs without the plane

    const CraterAnalysis fitted = analyze(tilted, plane);
    ASSERT_EQ(fitted.crater.status, CraterStatus::Found);
    EXPECT_TRUE(fitted.reference.plane);
    EXPECT_NEAR(fitted.reference.slope_x, 0.02, 5e-4);
    EXPECT_NEAR(fitted.reference.slope_z, -0.005, 5e-4);
    EXPECT_NEAR(fitted.crater.metrics.area_m2 / area, 1.0, 0.01);
    EXPECT_NEAR(fitted.crater.metrics.max_depth_m / on_flat.crater.metrics.max_depth_m, 1.0, 0.02);
    EXPECT_LT(fitted.reference.roughness_m, 2.0 * on_flat.reference.roughness_m);

    const CraterAnalysis flat_plane = analyze(flat, plane);
    EXPECT_LT(std::hypot(flat_plane.reference.slope_x, flat_plane.reference.slope_z), 5e-4);
    EXPECT_NEAR(flat_plane.crater.metrics.area_m2 / area, 1.0, 0.005);
    EXPECT_NE(analysis_report(fitted).to_json().find("\"reference_surface\": \"plane\""), std::string::npos);
}

}  // namespace
}  // namespace cratersim::morphology
