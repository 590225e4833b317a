// SPDX-License-Identifier: MIT
// Shape classes of the analytic prototypes, small margins on the boundaries, and the stability
// criterion: the class unchanged in >= 95 % of rotated, resampled (0.5x-4x), roughened, shifted
// variants away from boundaries. Also the pipeline on degenerate maps and on a grain bed.
#include <cmath>

#include <gtest/gtest.h>

#include "morphology/analyze.h"
#include "morphology/stability.h"
#include "stability_expect.h"

namespace cratersim::morphology {
namespace {

TEST(ShapeClass, PrototypesAndBoundaries)
{
    for (const StabilityCase& c : stability_cases()) {
        AnalysisOptions o;
        o.crater.grain_diameter_m = c.crater.grain_diameter_m;
        const CraterAnalysis a = analyze(render_synthetic(c.crater), o);
        ASSERT_EQ(a.crater.status, CraterStatus::Found) << c.name;
        EXPECT_EQ(a.shape.shape, c.expected) << c.name;
        EXPECT_EQ(a.classification().label, to_string(c.expected));
        if (c.near_boundary) EXPECT_LT(a.shape.margin, 0.05) << c.name;  // the classifier knows it is unsure
        else EXPECT_GT(a.shape.margin, 0.7) << c.name;
    }
}

// The textbook drop (a round head whose straight sides, tangent to it, meet at a point) is
// goutte-like ("drop-like") at every half-angle of 10-30 degrees, although its tail width T runs
// from 0.39 to 0.56, across the transitional and tadpole bands: it has no neck. Classes only: below
// ~15 degrees the last millimetres of the tip are narrower than a grain and the grain-scale outline
// rounds them off (L_x 3 % short at 10 degrees), a limit of the map, not of the classifier.
TEST(ShapeClass, TextbookDropsAreGoutteAtEveryHalfAngle)
{
    std::vector<StabilityCase> drops;
    for (const double beta : {10.0, 15.0, 20.0, 25.0, 30.0}) {
        StabilityCase c;
        c.name = "pointed_drop_" + std::to_string(static_cast<int>(beta));
        c.crater.shape.family = OutlineFamily::PointedDrop;
        c.crater.shape.half_angle_deg = beta;
        c.expected = ShapeClass::Goutte;
        drops.push_back(c);

        AnalysisOptions o;
        o.crater.grain_diameter_m = c.crater.grain_diameter_m;
        const ShapeFeatures f = analyze(render_synthetic(c.crater), o).shape.features;
        EXPECT_LT(f.tail_width, 0.58) << c.name;  // the tail-width rule alone would not call it goutte
        EXPECT_LT(f.neck, 0.001) << c.name;
    }
    StabilityOptions o;
    o.variants = 8;  // two of each resolution 0.5x-4x, 6 of them roughened (ShapeStability: 24)
    for (const StabilityRow& r : run_stability(o, drops)) {
        EXPECT_EQ(r.reference, ShapeClass::Goutte) << r.name;
        EXPECT_GT(r.reference_margin, 0.7) << r.name;
        EXPECT_GE(r.fraction_unchanged, 0.95) << r.name;
        EXPECT_GT(r.margin_min, 0.25) << r.name;
    }
}

TEST(ShapeClass, NeckOfConcaveAndNeckedProfiles)
{
    // A concave profile has no neck whatever its taper; a head, a neck and a tail of constant
    // width has one, and dips shallower than the tolerance are not counted.
    const std::vector<double> taper = {4, 7, 9, 10, 9.5, 8, 6, 4, 2, 0};
    EXPECT_LT(neck_depth(taper, 0.0), 1e-12);
    const std::vector<double> tadpole = {6, 9, 10, 9, 4, 3, 3, 3, 3, 2};
    const double n = neck_depth(tadpole, 0.0);
    EXPECT_GT(n, 0.15);
    EXPECT_LT(neck_depth(tadpole, 0.03), n);
    std::vector<double> noisy = taper;
    noisy[6] -= 0.2;  // 2 % of max w below the hull
    EXPECT_GT(neck_depth(noisy, 0.0), 0.0);
    EXPECT_EQ(neck_depth(noisy, 0.03), 0.0);
}

TEST(ShapeClass, HeadDirectionFollowsRotation)
{
    SyntheticCrater c;
    c.shape.family = OutlineFamily::Tadpole;
    AnalysisOptions o;
    o.crater.grain_diameter_m = c.grain_diameter_m;
    EXPECT_EQ(analyze(render_synthetic(c), o).shape.features.head_x_sign, -1);  // head at u = -1: uprange
    c.rotation_rad = M_PI;
    EXPECT_EQ(analyze(render_synthetic(c), o).shape.features.head_x_sign, 1);
}

TEST(ShapeClass, NoProfileIsNone)
{
    EXPECT_EQ(classify_shape(CraterMetrics{}).shape, ShapeClass::None);
    ElevationMap flat;
    flat.rows = flat.cols = 50;
    flat.cell_size_m = 1e-3;
    flat.elevation_m.assign(2500, 0.0f);
    const CraterAnalysis a = analyze(flat);
    EXPECT_EQ(a.crater.status, CraterStatus::NoCrater);
    EXPECT_EQ(a.classification().label, "none");
    for (float& v : flat.elevation_m) v = std::nanf("");
    const CraterAnalysis b = analyze(flat);
    EXPECT_EQ(b.crater.status, CraterStatus::NoData);
    EXPECT_EQ(b.classification().label, "none");
    EXPECT_NE(analysis_report(b).to_json().find("\"shape_class\": \"none\""), std::string::npos);
}

TEST(ShapeStability, ClassUnchangedInPerturbedVariants)
{
    StabilityOptions o;
    o.variants = 20;  // rotations, 0.5x/1x/2x/4x, roughness on 3 in 4, shifts up to 3 d
    expect_stable(run_stability(o));
}

TEST(ShapeStability, CsvAndReportHaveEveryCase)
{
    StabilityOptions o;
    o.variants = 1;
    o.resolutions = {1.0};
    const auto rows = run_stability(o);
    const std::string csv = stability_csv(rows);
    for (const auto& c : stability_cases()) EXPECT_NE(csv.find(c.name + ","), std::string::npos);
    EXPECT_NE(stability_report(rows).to_json().find("fraction_unchanged"), std::string::npos);
}

TEST(AnalyzeGrains, BowlInASphereBedIsACircle)
{
    // Simple-cubic bed (d = 2.5 mm, 5 layers, tops at y = 0) with the grains above a paraboloid
    // bowl (radius 24 mm, depth 10 mm) removed.
    const double d = 2.5e-3, r = d / 2, R = 0.024, H = 0.010, half = 0.06;
    std::vector<Eigen::Vector3d> centres;
    const int n = static_cast<int>(half / d);
    for (int layer = 0; layer < 6; ++layer)
        for (int i = -n; i <= n; ++i)
            for (int k = -n; k <= n; ++k) {
                const double x = i * d, z = k * d, y = r + layer * d, rho2 = (x * x + z * z) / (R * R);
                if (rho2 < 1 && y - r < H * (1 - rho2)) continue;
                centres.emplace_back(x, y, z);
            }
    GrainField g;
    g.resize(centres.size());
    for (std::size_t i = 0; i < centres.size(); ++i) {
        g.position_m.col(static_cast<Eigen::Index>(i)) = centres[i];
        g.radius_m(static_cast<Eigen::Index>(i)) = r;
    }
    const CraterAnalysis a = analyze(g);
    ASSERT_EQ(a.crater.status, CraterStatus::Found) << a.crater.message;
    EXPECT_EQ(a.classification().label, "circle");
    EXPECT_NEAR(a.map.cell_size_m, d / 4, 1e-15);
    EXPECT_NEAR(a.reference.level_m, 0.0, 0.25 * d);
    EXPECT_NEAR(a.crater.metrics.d_eq_m, 2 * R, 0.25 * 2 * R);
    EXPECT_NEAR(a.crater.metrics.max_depth_m, H, 1.5 * d);
    const Metrics m = a.metrics();
    EXPECT_EQ(m.front().first, "reference_level_m");
}

}  // namespace
}  // namespace cratersim::morphology
