// SPDX-License-Identifier: MIT
// Off-screen rendering (OSMesa, headless): spheres land on the expected pixels with the expected
// colours, colour and scale bars are faithful, culling hides nothing visible, overlays are placed
// where their geometry says, and failures are clear.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "render/views.h"
#include "tests/render/synthetic_bed.h"

namespace cratersim::render {
namespace {

GrainField spheres(std::initializer_list<std::array<double, 4>> xyzr)
{
    GrainField g;
    g.resize(xyzr.size());
    Eigen::Index i = 0;
    for (const auto& s : xyzr) {
        g.position_m.col(i) << s[0], s[1], s[2];
        g.radius_m[i] = s[3];
        ++i;
    }
    g.material_names = {"sand"};
    return g;
}

ViewOptions bare(int size, std::array<double, 4> region)
{
    ViewOptions o;
    o.width = size;
    o.height = size;
    o.region_m = region;
    o.color_bar = false;
    o.scale_bar = false;
    o.supersample = 1;
    o.relief_shading = 0.0;
    return o;
}

bool is_white(Rgb c) { return c[0] == 255 && c[1] == 255 && c[2] == 255; }

// Tolerance on a colour channel: 8-bit rounding of the colour map plus the float elevation.
constexpr int kChannelTolerance = 3;

TEST(RenderTop, SingleSphereAppearsAtItsPixelsWithItsColour)
{
    // Top of the sphere at elevation -y + r = 0.001 + 0.002 = 3 mm: 0.6 of the [0, 5] mm range.
    const GrainField g = spheres({{0.004, -0.001, -0.003, 0.002}});
    ViewOptions o = bare(200, {-0.01, 0.01, -0.01, 0.01});
    o.elevation_min_m = 0.0;
    o.elevation_max_m = 0.005;
    const Rendered r = render_top_view(g, o);
    const PlotFrame& f = r.info.frame;
    ASSERT_EQ(f.width, f.height);

    const auto c = f.to_pixel(0.004, -0.003);
    const int cx = static_cast<int>(c[0]), cy = static_cast<int>(c[1]);
    const Rgb expected = ColorMap::viridis().at(0.6);
    const Rgb got = r.image.pixel(cx, cy);
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(got[ch], expected[ch], kChannelTolerance) << "channel " << ch;
    const float e = r.info.elevation_m[static_cast<std::size_t>(cy - f.y0) * f.width + (cx - f.x0)];
    EXPECT_NEAR(e, 0.003, 0.002 * 0.01);  // within 1 % of the radius at the pixel centre

    // The disc covers pi (r px)^2 pixels (3 %), nothing outside 1.2 r.
    const double rpx = 0.002 * f.pixels_per_m();
    int covered = 0;
    for (int y = f.y0; y < f.y0 + f.height; ++y)
        for (int x = f.x0; x < f.x0 + f.width; ++x) {
            const bool inside = !is_white(r.image.pixel(x, y));
            covered += inside;
            const double d = std::hypot(x + 0.5 - c[0], y + 0.5 - c[1]);
            if (d > 1.2 * rpx) {
                EXPECT_FALSE(inside) << x << "," << y;
            }
            if (d < 0.8 * rpx) {
                EXPECT_TRUE(inside) << x << "," << y;
            }
        }
    EXPECT_NEAR(covered, M_PI * rpx * rpx, 0.03 * M_PI * rpx * rpx);
}

TEST(RenderTop, AxesFollowTheFrame)
{
    // x to the right; z (left of the motion) up; a higher sphere hides a lower one.
    const GrainField g = spheres(
        {{0.006, 0.0, 0.0, 0.001}, {0.0, 0.0, 0.006, 0.001}, {-0.006, 0.0, 0.0, 0.001}, {-0.0055, -0.003, 0.0, 0.001}});
    ViewOptions o = bare(160, {-0.01, 0.01, -0.01, 0.01});
    const Rendered r = render_top_view(g, o);
    const PlotFrame& f = r.info.frame;
    const auto right = f.to_pixel(0.006, 0.0), up = f.to_pixel(0.0, 0.006);
    EXPECT_GT(right[0], f.x0 + 0.75 * f.width);
    EXPECT_LT(up[1], f.y0 + 0.25 * f.height);
    EXPECT_FALSE(is_white(r.image.pixel(static_cast<int>(right[0]), static_cast<int>(right[1]))));
    EXPECT_FALSE(is_white(r.image.pixel(static_cast<int>(up[0]), static_cast<int>(up[1]))));
    // Where the raised sphere overlaps the lower one, the surface is the raised one's.
    const auto both = f.to_pixel(-0.0055, 0.0);
    const float e =
        r.info
            .elevation_m[static_cast<std::size_t>(both[1] - f.y0) * f.width + static_cast<std::size_t>(both[0] - f.x0)];
    EXPECT_GT(e, 0.003);
}

TEST(RenderTop, ColourBarRangeEqualsDataRange)
{
    const GrainField g = testing::synthetic_bed(0.03, 1.25e-3, 4, 0.012, 0.005);
    ViewOptions o;
    o.width = 400;
    o.height = 360;
    o.supersample = 1;
    const Rendered r = render_top_view(g, o);
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    for (float e : r.info.elevation_m)
        if (!std::isnan(e)) lo = std::min(lo, double(e)), hi = std::max(hi, double(e));
    EXPECT_DOUBLE_EQ(r.info.elevation_min_m, lo);
    EXPECT_DOUBLE_EQ(r.info.elevation_max_m, hi);
    // The highest surface point is the highest grain top, to within a pixel's sag of the cap.
    double top = -HUGE_VAL;
    for (Eigen::Index i = 0; i < g.position_m.cols(); ++i) top = std::max(top, -g.position_m(1, i) + g.radius_m[i]);
    EXPECT_NEAR(hi, top, 0.02 * 1.25e-3);
    // The bar runs from the map's maximum colour at its top to its minimum at its bottom.
    const auto& bar = r.info.color_bar_px;
    ASSERT_GT(bar[3], bar[1]);
    const int mid_x = (bar[0] + bar[2]) / 2;
    const ColorMap cmap = ColorMap::viridis();
    for (int ch = 0; ch < 3; ++ch) {
        EXPECT_NEAR(r.image.pixel(mid_x, bar[1])[ch], cmap.at(1.0)[ch], 1);
        EXPECT_NEAR(r.image.pixel(mid_x, bar[3])[ch], cmap.at(0.0)[ch], 1);
    }
}

TEST(RenderTop, ScaleBarLengthMatchesTheScale)
{
    const GrainField g = testing::synthetic_bed(0.03, 1.25e-3, 2, 0.0, 0.0);
    ViewOptions o;
    o.width = 500;
    o.height = 400;
    const Rendered r = render_top_view(g, o);
    const PlotFrame& f = r.info.frame;
    EXPECT_EQ(r.info.scale_bar_m, 0.01);  // a round length, at most a quarter of the ~62 mm width
    EXPECT_EQ(r.info.scale_bar_px, std::lround(r.info.scale_bar_m * f.pixels_per_m()));
    // Count the bar's black pixels along a row through it.
    const int y = f.y0 + f.height - f.height / 20 - std::max(4, f.height / 80) / 2 - 1;
    int run = 0;
    for (int x = f.x0; x < f.x0 + f.width; ++x) run += r.image.pixel(x, y) == Rgb{0, 0, 0};
    EXPECT_NEAR(run, r.info.scale_bar_px, 1);
}

TEST(RenderTop, CullingHidesNothingVisible)
{
    // A deep bed: most grains are buried. The culling rule is exact for top views; pixels may only
    // differ where two surfaces tie in the 24-bit depth buffer (either is right): at most 1e-4.
    const GrainField g = testing::synthetic_bed(0.03, 1.25e-3, 30, 0.015, 0.008);
    ViewOptions o;
    o.width = 300;
    o.height = 300;
    o.elevation_min_m = -0.02;
    o.elevation_max_m = 0.002;
    const Rendered culled = render_top_view(g, o);
    o.cull_hidden = false;
    const Rendered all = render_top_view(g, o);
    EXPECT_EQ(all.info.grains_drawn, g.size());
    EXPECT_LT(culled.info.grains_drawn, g.size() * 6 / 10);  // it does skip grains
    int differing = 0;
    for (int y = 0; y < all.image.height; ++y)
        for (int x = 0; x < all.image.width; ++x) differing += culled.image.pixel(x, y) != all.image.pixel(x, y);
    EXPECT_LE(differing, all.info.frame.width * all.info.frame.height / 10000);
}

TEST(RenderOblique, ProjectileIsDrawnInSteelGrey)
{
    const GrainField g = testing::synthetic_bed(0.03, 1.25e-3, 3, 0.012, 0.004);
    ObliqueOptions o;
    o.view.width = 320;
    o.view.height = 240;
    o.view.color_bar = false;
    o.target_m = std::array<double, 3>{0.0, 0.0, 0.0};
    const Rendered with = render_oblique_view(g, SphereShape{{0.0, -0.006, 0.0}, 0.0125}, o);
    const Rendered without = render_oblique_view(g, std::nullopt, o);
    // The image centre looks at the projectile: grey (r ~ g ~ b) there, viridis without it.
    const Rgb c = with.image.pixel(with.info.frame.x0 + with.info.frame.width / 2,
                                   with.info.frame.y0 + with.info.frame.height / 2);
    EXPECT_LT(std::abs(int(c[0]) - int(c[2])), 30);
    EXPECT_GT(int(c[0]), 60);
    EXPECT_NE(with.image.rgb, without.image.rgb);
}

TEST(RenderTrajectory, ImpactEmptyCircleFinalFilledCircle)
{
    // Touches the surface (bottom at y = 0) at the first sample.
    const Trajectory t = testing::straight_trajectory(20, {-0.05, -0.0125, 0.0}, {0.05, -0.0025, 0.0}, 0.01);
    ViewOptions o;
    o.width = 600;
    o.height = 300;
    o.color_bar = false;
    o.scale_bar = false;
    const Rendered r = render_trajectory(t, 0.0125, nullptr, TrajectoryPlane::Side, o);
    const PlotFrame& f = r.info.frame;
    const auto first = f.to_pixel(-0.05, 0.0125), last = f.to_pixel(0.05, 0.0025);
    const double rpx = 0.0125 * f.pixels_per_m();
    EXPECT_EQ(r.image.pixel(static_cast<int>(last[0]), static_cast<int>(last[1])), (Rgb{0, 0, 0}));  // filled
    // Empty: the impact circle's centre is not black, its rim is.
    EXPECT_NE(r.image.pixel(static_cast<int>(first[0] + 0.3 * rpx), static_cast<int>(first[1] + 0.5 * rpx)),
              (Rgb{0, 0, 0}));
    EXPECT_EQ(r.image.pixel(static_cast<int>(first[0]), static_cast<int>(std::lround(first[1] + rpx - 0.5))),
              (Rgb{0, 0, 0}));
}

TEST(RenderOutline, OutlineDrawnAtItsGeometry)
{
    const GrainField g = testing::synthetic_bed(0.03, 1.25e-3, 3, 0.012, 0.004);
    CraterOverlay ov;
    for (int k = 0; k < 90; ++k) {
        const double a = 2 * M_PI * k / 90;
        ov.outline_m.push_back({0.012 * std::cos(a), 0.012 * std::sin(a)});
    }
    ov.legend = {"class: circle"};
    ViewOptions o;
    o.width = 400;
    o.height = 400;
    const Rendered r = render_outline(g, ov, o);
    const auto p = r.info.frame.to_pixel(0.012, 0.0);
    // The outline's colour (crimson) lies on the circle's rightmost point.
    bool found = false;
    for (int dx = -2; dx <= 2 && !found; ++dx) {
        const Rgb c = r.image.pixel(static_cast<int>(p[0]) + dx, static_cast<int>(p[1]));
        found = c[0] > 180 && c[1] < 80 && c[2] < 110;
    }
    EXPECT_TRUE(found);
}

TEST(RenderErrors, UnsupportedSizeIsBadInput)
{
    const GrainField g = spheres({{0, 0, 0, 0.001}});
    ViewOptions o;
    o.width = 0;
    try {
        render_top_view(g, o);
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("image size 0x1024 is not supported: allowed 16 to 8192"),
                  std::string::npos)
            << e.what();
    }
    o.width = 20000;
    EXPECT_THROW(render_top_view(g, o), InputError);
}

TEST(RenderErrors, NoContextIsAClearRenderError)
{
    // Mesa refuses a 4.5 core context under MESA_GL_VERSION_OVERRIDE=3.3. Mesa's threads make
    // fork() unsafe once GL was used, so the check runs in a fresh copy of this test binary.
    if (std::getenv("CRATERSIM_NO_CONTEXT_CHILD")) {
        try {
            render_top_view(spheres({{0, 0, 0, 0.001}}), bare(64, {-0.01, 0.01, -0.01, 0.01}));
        } catch (const RenderError& e) {
            std::_Exit(std::string(e.what()).rfind("no OpenGL context", 0) == 0 ? 0 : 3);
        } catch (...) {
            std::_Exit(4);
        }
        std::_Exit(5);
    }
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        ::setenv("MESA_GL_VERSION_OVERRIDE", "3.3", 1);
        ::setenv("CRATERSIM_NO_CONTEXT_CHILD", "1", 1);
        const char* argv[] = {"render_tests", "--gtest_filter=RenderErrors.NoContextIsAClearRenderError", nullptr};
        ::execv("/proc/self/exe", const_cast<char* const*>(argv));
        ::_exit(127);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0) << "3: wrong message, 4: other exception, 5: no error, 127: exec failed";
}

TEST(RenderIo, PngRoundTrip)
{
    Image img(7, 5, {10, 20, 30});
    img.set(3, 2, {200, 100, 0});
    const std::string path = ::testing::TempDir() + "cratersim_png_round_trip.png";
    write_png(path, img);
    const Image back = read_png(path);
    EXPECT_EQ(back.width, 7);
    EXPECT_EQ(back.height, 5);
    EXPECT_EQ(back.rgb, img.rgb);
    std::remove(path.c_str());
    EXPECT_THROW(write_png("/nonexistent-dir/x.png", img), IoError);
}

}  // namespace
}  // namespace cratersim::render

namespace cratersim::render {
namespace {

TEST(RenderRange, AStragglerDoesNotSetTheColourRangeAndIsMarked)
{
    // A bed with a crater, and one grain 50 mm above it (in flight, or on the wall).
    const GrainField bed = testing::synthetic_bed(0.03, 1.25e-3, 4, 0.012, 0.005);
    const Eigen::Index n = bed.position_m.cols();
    GrainField g;
    g.resize(static_cast<std::size_t>(n) + 1);
    g.position_m.leftCols(n) = bed.position_m;
    g.radius_m.head(n) = bed.radius_m;
    g.position_m.col(n) << 0.02, -0.05, 0.0;
    g.radius_m[n] = 1.25e-3;
    g.material_names = bed.material_names;
    ViewOptions o;
    o.width = 400;
    o.height = 360;
    const Rendered r = render_top_view(g, o);
    // The range is the bed's (rim ~ +1.4 mm, crater ~ -7.5 mm), not -7.5..+51 mm.
    EXPECT_LT(r.info.elevation_max_m, 0.003);
    EXPECT_LT(r.info.elevation_min_m, -0.006);
    EXPECT_GT(r.info.pixels_above_range, 0u);
    EXPECT_EQ(r.info.pixels_below_range, 0u);
    // The straggler is drawn in the marker colour, and the bar shows a triangle of it.
    const auto p = r.info.frame.to_pixel(0.02, 0.0);
    const Rgb c = r.image.pixel(static_cast<int>(p[0]), static_cast<int>(p[1]));
    EXPECT_GT(c[0], 200);
    EXPECT_LT(c[1], 60);
    EXPECT_GT(c[2], 150);
    const auto& bar = r.info.color_bar_px;
    const Rgb tip = r.image.pixel((bar[0] + bar[2]) / 2, bar[1] - 4);
    EXPECT_GT(tip[0], 200);
    EXPECT_LT(tip[1], 60);
}

TEST(RenderSize, TheDocumentedBoundsRender)
{
    const GrainField g = testing::synthetic_bed(0.03, 1.25e-3, 2, 0.012, 0.005);
    for (const auto& [w, h] : {std::pair{kMinImageSide, kMinImageSide}, {kMinImageSide, kMaxImageSide}}) {
        ViewOptions o;
        o.width = w;
        o.height = h;
        o.title = "a title that cannot fit";
        const Rendered r = render_top_view(g, o);
        EXPECT_EQ(r.image.width, w);
        EXPECT_EQ(r.image.height, h);
        EXPECT_GT(r.info.frame.width, 0);
    }
    ViewOptions big;
    big.width = kMaxImageSide + 1;
    EXPECT_THROW(render_top_view(g, big), InputError);
}

TEST(RenderOverlay, OverlaysStayInsideThePlotFrame)
{
    const GrainField g = testing::synthetic_bed(0.03, 1.25e-3, 3, 0.012, 0.005);
    ViewOptions o;
    o.width = 300;
    o.height = 300;
    CraterOverlay ov;
    // Arrows and an ellipse reaching far outside the region shown (onto where the colour bar is).
    ov.outline_m = {{-0.01, -0.01}, {0.2, -0.01}, {0.2, 0.01}, {-0.01, 0.01}};
    ov.ellipse_center_m = std::array<double, 2>{0.0, 0.0};
    ov.ellipse_semi_major_m = 0.5;
    ov.ellipse_semi_minor_m = 0.01;
    ov.l_x_m = std::array<std::array<double, 2>, 2>{{{-0.5, -0.02}, {0.5, -0.02}}};
    ov.l_z_m = std::array<std::array<double, 2>, 2>{{{0.2, -0.5}, {0.2, 0.5}}};
    const Rendered plain = render_top_view(g, o);
    const Rendered drawn = render_outline(g, ov, o);
    const PlotFrame& f = drawn.info.frame;
    int changed_outside = 0, changed_inside = 0;
    for (int y = 0; y < o.height; ++y)
        for (int x = 0; x < o.width; ++x) {
            const bool inside = x >= f.x0 && x < f.x0 + f.width && y >= f.y0 && y < f.y0 + f.height;
            const bool changed = plain.image.pixel(x, y) != drawn.image.pixel(x, y);
            (inside ? changed_inside : changed_outside) += changed ? 1 : 0;
        }
    EXPECT_EQ(changed_outside, 0);
    EXPECT_GT(changed_inside, 100);
}

}  // namespace
}  // namespace cratersim::render
