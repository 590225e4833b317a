// SPDX-License-Identifier: MIT
// The rendered top view and morphology's elevation map of the same bed tell the same story: the
// image's colours, decoded through the colour map, correlate with the map above 0.95.
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "morphology/elevation.h"
#include "render/views.h"
#include "tests/render/synthetic_bed.h"

namespace cratersim::render {
namespace {

// Elevation a pixel's colour stands for: the nearest colour-map entry, scaled to the range.
double decode(Rgb c, const ColorMap& cmap, double lo, double hi)
{
    int best = 0;
    long best_d = std::numeric_limits<long>::max();
    for (int i = 0; i < 256; ++i) {
        const Rgb& t = cmap.table()[static_cast<std::size_t>(i)];
        long d = 0;
        for (int ch = 0; ch < 3; ++ch) d += long(c[ch] - t[ch]) * long(c[ch] - t[ch]);
        if (d < best_d) best_d = d, best = i;
    }
    return lo + (hi - lo) * best / 255.0;
}

TEST(RenderAgreement, TopViewCorrelatesWithMorphologyElevationMap)
{
    const GrainField g = testing::synthetic_bed(0.04, 1.25e-3, 6, 0.02, 0.009);
    const ElevationMap map = morphology::rasterize_top_surface(g);
    ViewOptions o;  // what users get: default shading, supersampling, bars
    o.width = 900;
    o.height = 800;
    o.region_m = std::array<double, 4>{map.origin_x_m, map.origin_x_m + map.cols * map.cell_size_m, map.origin_z_m,
                                       map.origin_z_m + map.rows * map.cell_size_m};
    const Rendered r = render_top_view(g, o);
    const PlotFrame& f = r.info.frame;
    const ColorMap cmap = ColorMap::viridis();

    // Resample both to one grid of grain-sized blocks (4 x 4 cells of d/4): the map holds the
    // highest point over each cell's footprint, the image a point sample per pixel, so they are
    // compared where that sub-grain difference averages out. The image side decodes colours.
    constexpr int kBlock = 4;
    const int brows = map.rows / kBlock, bcols = map.cols / kBlock;
    std::vector<double> bm(static_cast<std::size_t>(brows) * bcols, 0), bi(bm.size(), 0);
    std::vector<int> cm(bm.size(), 0), ci(bm.size(), 0);
    for (int i = 0; i < brows * kBlock; ++i)
        for (int j = 0; j < bcols * kBlock; ++j) {
            const std::size_t b = static_cast<std::size_t>(i / kBlock) * bcols + j / kBlock;
            const float m = map.at(i, j);
            if (!std::isnan(m)) bm[b] += m, ++cm[b];
            const double x = map.origin_x_m + (j + 0.5) * map.cell_size_m;
            const double z = map.origin_z_m + (i + 0.5) * map.cell_size_m;
            const auto p = f.to_pixel(x, z);
            const Rgb c = r.image.pixel(static_cast<int>(p[0]), static_cast<int>(p[1]));
            if (c == Rgb{255, 255, 255}) continue;  // background
            bi[b] += decode(c, cmap, r.info.elevation_min_m, r.info.elevation_max_m), ++ci[b];
        }
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    int n = 0;
    for (std::size_t b = 0; b < bm.size(); ++b) {
        if (cm[b] < kBlock * kBlock || ci[b] < kBlock * kBlock) continue;  // whole blocks only
        const double m = bm[b] / cm[b], v = bi[b] / ci[b];
        sx += m, sy += v, sxx += m * m, syy += v * v, sxy += m * v, ++n;
    }
    ASSERT_GT(n, brows * bcols / 2);
    const double cov = sxy / n - (sx / n) * (sy / n);
    const double corr = cov / std::sqrt((sxx / n - (sx / n) * (sx / n)) * (syy / n - (sy / n) * (sy / n)));
    RecordProperty("correlation", std::to_string(corr));
    EXPECT_GT(corr, 0.95) << "correlation " << corr;
}

}  // namespace
}  // namespace cratersim::render
