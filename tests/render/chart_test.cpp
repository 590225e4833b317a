// SPDX-License-Identifier: MIT
// Charts through PLplot: the PNG has the asked size, a series is drawn where its data says (rising
// data rises on the page, on linear and log axes), and bad input is refused with nothing written.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "render/chart.h"
#include "render/image.h"
#include "tests/support/test_support.h"

namespace cratersim::render {
namespace {

// Correlation between page x and page height (-y) of the pixels in the first series' colour
// (31, 119, 180), and how many there are; right of the legend (top left, inside the box).
struct Trace {
    double correlation = 0.0;
    std::size_t pixels = 0;
};
Trace trace_of(const Image& im)
{
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    std::size_t n = 0;
    for (int y = 0; y < im.height; ++y)
        for (int x = im.width * 2 / 5; x < im.width; ++x) {
            const Rgb c = im.pixel(x, y);
            if (std::abs(c[0] - 31) > 30 || std::abs(c[1] - 119) > 30 || std::abs(c[2] - 180) > 30) continue;
            const double u = x, v = -static_cast<double>(y);
            sx += u, sy += v, sxx += u * u, syy += v * v, sxy += u * v;
            ++n;
        }
    Trace t;
    t.pixels = n;
    if (n < 2) return t;
    const double m = static_cast<double>(n);
    const double cov = sxy / m - sx / m * sy / m, vx = sxx / m - sx / m * sx / m, vy = syy / m - sy / m * sy / m;
    t.correlation = cov / std::sqrt(vx * vy);
    return t;
}

TEST(Chart, SeriesIsDrawnWhereItsDataSays)
{
    testing::TempDir dir;
    for (const bool log : {false, true}) {
        for (const double sign : {1.0, -1.0}) {
            Chart c;
            c.title = "test";
            c.x_label = "x (m)";
            c.y_label = "y (s)";
            c.log_x = c.log_y = log;
            ChartSeries s;
            s.label = "data";
            s.style = ChartSeries::Style::Line;
            for (int i = 1; i <= 20; ++i) {
                s.x.push_back(0.05 * i);
                // Straight on the page: a line, or on log axes a power law.
                s.y.push_back(log ? std::pow(0.05 * i, sign) : (sign > 0 ? 0.05 * i : 1.05 - 0.05 * i));
            }
            c.series = {s};
            const std::string path = dir.path() + "/c.png";
            if (log && sign < 0)
                c.series.push_back(ChartSeries{"bound", {0.05, 1.0}, {0.1, 2.0}, ChartSeries::Style::DashedLine});
            write_chart_png(c, path);
            const Image im = read_png(path);
            EXPECT_EQ(im.width, 960);
            EXPECT_EQ(im.height, 640);
            const Trace t = trace_of(im);
            EXPECT_GT(t.pixels, 300u) << "log " << log;  // a line across most of the plot box
            EXPECT_GT(sign * t.correlation, 0.95) << "log " << log << " sign " << sign;
        }
    }
}

TEST(Chart, BadInputIsRefusedAndNothingWritten)
{
    testing::TempDir dir;
    const std::string path = dir.path() + "/c.png";
    Chart c;
    EXPECT_THROW(write_chart_png(c, path), InputError);  // no series
    c.series = {ChartSeries{"a", {1.0, 2.0}, {1.0}, ChartSeries::Style::Line}};
    EXPECT_THROW(write_chart_png(c, path), InputError);  // unequal lengths
    c.log_y = true;
    c.series = {ChartSeries{"a", {1.0, 2.0}, {0.0, -1.0}, ChartSeries::Style::Line}};
    EXPECT_THROW(write_chart_png(c, path), InputError);  // nothing positive on a log axis
    EXPECT_FALSE(std::filesystem::exists(path));
    EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

// Dark (text, axes) pixels in columns [x0, x1) of the image.
std::size_t dark_pixels(const Image& im, int x0, int x1)
{
    std::size_t n = 0;
    for (int y = 0; y < im.height; ++y)
        for (int x = x0; x < x1; ++x) {
            const Rgb c = im.pixel(x, y);
            if (c[0] < 100 && c[1] < 100 && c[2] < 100) ++n;
        }
    return n;
}

TEST(Figure, ALongLegendLabelGoesOnOverLinesInsideThePage)
{
    // A study's setting names run to 60 characters and more: the legend's column holds about 41
    // at 1280 px. Written on one line, the label ran past the legend's box and off the page.
    testing::TempDir dir;
    const auto figure = [](const std::string& label) {
        Figure f;
        FigurePanel p;
        p.x_label = "x (m)";
        p.y_label = "y (s)";
        p.series.push_back(FigureSeries{label, {1.0, 2.0, 3.0}, {1.0, 4.0, 9.0}});
        f.panels = {p};
        f.legend = {{"settings", Marker::None, false, false, -2}, {label, Marker::Circle, false, false, 0}};
        return f;
    };
    const std::string path = dir.path() + "/f.png";
    write_figure(figure("short"), path);
    const Image plain = read_png(path);
    // The legend's box ends at 0.995 of the width: the last 4 columns are the page's margin.
    ASSERT_EQ(plain.width, 1280);
    EXPECT_EQ(dark_pixels(plain, plain.width - 4, plain.width), 0u);
    std::string label = "default shortcuts (dt 4e-6 s, sleeping grains, the far bed held),";
    label += " measured on three beds of the paper's fig4a scene";
    write_figure(figure(label), path);
    const Image im = read_png(path);
    EXPECT_EQ(dark_pixels(im, im.width - 4, im.width), 0u) << "the label runs off the page";
    // Its words are all there, over more lines: the legend's box (its right border: the last
    // column from the right with a run of dark pixels) is taller than with the short label.
    const auto box_height = [](const Image& m) {
        for (int x = m.width - 1; x > m.width / 2; --x)
            if (const std::size_t n = dark_pixels(m, x, x + 1); n >= 20) return n;
        return std::size_t{0};
    };
    EXPECT_GT(box_height(im), box_height(plain) + 30);
}

}  // namespace
}  // namespace cratersim::render
