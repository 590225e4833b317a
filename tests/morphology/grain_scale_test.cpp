// SPDX-License-Identifier: MIT
// The grain size read from a map's caps (estimate_grain_scale): deposited beds of known d at every
// cell size and in any unit, terrains told apart, and a grain-field crater measured with the
// estimate as with the true d.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "morphology/analyze.h"
#include "morphology/grain_scale.h"
#include "morphology/synthetic.h"

namespace cratersim::morphology {
namespace {

GrainScale estimate(const ElevationMap& raw)
{
    ElevationMap map = raw;
    const ReferenceLevel level = measure_reference_level(map);
    EXPECT_TRUE(level.valid) << level.message;
    level_map(map, level);
    return estimate_grain_scale(map, level);
}

ElevationMap raster(const GrainField& f, double cells_per_d)
{
    RasterOptions o;
    o.cell_size_m = mean_grain_diameter(f) / cells_per_d;
    return rasterize_top_surface(f, o);
}

TEST(GrainScale, ReadFromTheCapsOfADepositedBedAtEveryCellSizeAndInAnyUnit)
{
    // Polydisperse spheres (d +- 16 %, the paper's 2.1-2.9 mm) laid at random: measured 0.99-1.06 d
    // at cells of d/8 to d/2 for two seeds (the most at d/3); 8 % is the bound.
    for (const unsigned seed : {1u, 2u}) {
        DepositedBed b;
        b.half_width_m = 20 * b.grain_diameter_m;
        b.seed = seed;
        const GrainField grains = deposit_grains(b);
        const double d = mean_grain_diameter(grains);
        for (const double k : {8.0, 6.0, 4.0, 3.0, 2.0}) {
            const GrainScale g = estimate(raster(grains, k));
            ASSERT_TRUE(g.grain_field) << "cell d/" << k << ": " << g.message;
            EXPECT_NEAR(g.diameter_m / d, 1.0, 0.08) << "cell d/" << k << ": " << g.message;
            EXPECT_GE(g.caps, 50);
            EXPECT_LE(g.cap_radius_q25_m, g.cap_radius_m);
            EXPECT_GE(g.cap_radius_q75_m, g.cap_radius_m);
        }
        // The same bed with metre boulders: the same estimate in d (the method has no scale).
        DepositedBed boulders = b;
        boulders.grain_diameter_m = 2.5;
        boulders.half_width_m = 50.0;
        const GrainField big = deposit_grains(boulders);
        const GrainScale small = estimate(raster(grains, 4.0)), large = estimate(raster(big, 4.0));
        ASSERT_TRUE(large.grain_field) << large.message;
        EXPECT_NEAR(large.diameter_m / mean_grain_diameter(big), small.diameter_m / d, 0.01);
    }
}

TEST(GrainScale, TerrainsAndUnresolvedGrainsAreNotGrainFields)
{
    // A smooth crater (no caps), and value noise of 0.1 d and 0.2 d peak on a lattice of d (bumps of
    // the grain's curvature, but low: relief 0.03-0.12 of it), at two cell sizes.
    for (const double noise : {0.0, 0.1, 0.2})
        for (const double k : {8.0, 4.0}) {
            SyntheticCrater c;
            c.noise_m = noise * c.grain_diameter_m;
            c.cell_size_m = c.grain_diameter_m / k;
            const GrainScale g = estimate(render_synthetic(c));
            EXPECT_FALSE(g.grain_field) << "noise " << noise << " d, cell d/" << k << ": " << g.message;
            EXPECT_EQ(g.diameter_m, 0.0);
            EXPECT_FALSE(g.message.empty());
        }
    // Grains of under two cells: their caps measure 1.1-1.2 cells whatever d (+2 % at 1.5 cells per
    // d, +64 % at one), so they are not taken.
    DepositedBed b;
    b.half_width_m = 20 * b.grain_diameter_m;
    for (const double k : {1.0, 1.5}) {
        const GrainScale coarse = estimate(raster(deposit_grains(b), k));
        EXPECT_FALSE(coarse.grain_field) << "cell d/" << k << ": " << coarse.message;
    }
}

TEST(GrainScale, AGrainFieldCraterOfUnknownDIsMeasuredAsWithTheTrueD)
{
    // A bowl 40 mm across and 10 mm deep in a deposited bed of 2.5 mm grains, as a map (no grains):
    // with the estimate the crater is the one the true d gives; the roughness threshold of an
    // unknown d (what `--grain-diameter none` does) finds a much smaller one.
    DepositedBed b;
    b.bowl_diameter_m = 0.04;
    b.bowl_depth_m = 0.01;
    const GrainField grains = deposit_grains(b);
    const ElevationMap map = raster(grains, 4.0);
    AnalysisOptions given;
    given.crater.grain_diameter_m = mean_grain_diameter(grains);
    const CraterAnalysis truth = analyze(map, given);
    ASSERT_EQ(truth.crater.status, CraterStatus::Found) << truth.crater.message;
    EXPECT_EQ(truth.grain_diameter_source, GrainDiameterSource::Given);

    AnalysisOptions autod;
    autod.estimate_grain_diameter = true;
    autod.reference.fit_plane = true;  // what analyze --dem asks for a map of unknown d
    const CraterAnalysis a = analyze(map, autod);
    ASSERT_EQ(a.crater.status, CraterStatus::Found) << a.crater.message;
    ASSERT_EQ(a.grain_diameter_source, GrainDiameterSource::Estimated) << a.grain_scale->message;
    EXPECT_NEAR(a.grain_diameter_m / given.crater.grain_diameter_m, 1.0, 0.06);
    EXPECT_FALSE(a.reference.plane) << "a grain field is levelled as a bed";
    EXPECT_NEAR(a.crater.metrics.area_m2 / truth.crater.metrics.area_m2, 1.0, 0.03);
    EXPECT_EQ(a.shape.shape, truth.shape.shape);

    AnalysisOptions unknown = autod;
    unknown.estimate_grain_diameter = false;
    const CraterAnalysis rough = analyze(map, unknown);
    EXPECT_EQ(rough.grain_diameter_source, GrainDiameterSource::Unknown);
    EXPECT_FALSE(rough.grain_scale.has_value());
    if (rough.crater.status == CraterStatus::Found) {
        EXPECT_LT(rough.crater.metrics.area_m2, 0.8 * truth.crater.metrics.area_m2);
    }
}

}  // namespace
}  // namespace cratersim::morphology
