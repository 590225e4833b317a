// SPDX-License-Identifier: MIT
#include "render/chart.h"

#include <plplot/plstream.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>
#include <system_error>

#include "core/errors.h"
#include "core/output_file.h"

namespace cratersim::render {
namespace {

// PLplot keeps global state (its stream table, driver list): one chart at a time.
std::mutex g_plplot;

// PLplot's fatal errors call exit() unless this handler returns 0; it records the message and
// returns 1 (abort) only where PLplot cannot go on, so that at least the message is kept.
thread_local std::string g_plplot_error;
int on_plplot_error(const char* message)
{
    g_plplot_error = message ? message : "unknown error";
    return 1;
}

struct Range {
    double lo = std::numeric_limits<double>::infinity();
    double hi = -std::numeric_limits<double>::infinity();
    void add(double v)
    {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
    }
    bool valid() const { return lo <= hi; }
};

// The data range, widened by 5 % (on a log axis: in decades), never empty.
void pad(Range& r, bool log)
{
    if (r.hi == r.lo) {
        const double w = log ? 0.5 : (r.lo == 0.0 ? 1.0 : 0.1 * std::abs(r.lo));
        r.lo -= w;
        r.hi += w;
        return;
    }
    const double m = 0.05 * (r.hi - r.lo);
    r.lo -= m;
    r.hi += m;
}

bool usable(double v, bool log) { return std::isfinite(v) && (!log || v > 0.0); }

}  // namespace

void write_chart_png(const Chart& c, const std::string& path)
{
    if (c.series.empty()) throw InputError("chart " + path + ": no series to draw");
    Range xr, yr;
    for (const ChartSeries& s : c.series) {
        if (s.x.size() != s.y.size())
            throw InputError("chart " + path + ": series '" + s.label + "' has " + std::to_string(s.x.size()) +
                             " x and " + std::to_string(s.y.size()) + " y values");
        for (std::size_t i = 0; i < s.x.size(); ++i) {
            if (!usable(s.x[i], c.log_x) || !usable(s.y[i], c.log_y)) continue;
            xr.add(c.log_x ? std::log10(s.x[i]) : s.x[i]);
            yr.add(c.log_y ? std::log10(s.y[i]) : s.y[i]);
        }
    }
    if (!xr.valid())
        throw InputError("chart " + path + ": no point to draw (every value non-finite, or <= 0 on a log axis)");
    pad(xr, c.log_x);
    pad(yr, c.log_y);

    const std::string target = resolve_links(path);
    const std::string tmp = temporary_path(target);
    Temporary guard(tmp);
    {
        std::lock_guard<std::mutex> lock(g_plplot);
        g_plplot_error.clear();
        plstream pls;
        pls.sexit(on_plplot_error);
        pls.sdev("pngcairo");
        pls.sfnam(tmp.c_str());
        pls.spage(0.0, 0.0, c.width_px, c.height_px, 0, 0);
        pls.scolbg(255, 255, 255);
        // Palette: 0 background, 1 axes and text (black), then the series' colours.
        pls.scol0(1, 0, 0, 0);
        const int palette[][3] = {{31, 119, 180},  {214, 39, 40},  {44, 160, 44},
                                  {148, 103, 189}, {255, 127, 14}, {127, 127, 127}};
        for (int k = 0; k < 6; ++k) pls.scol0(2 + k, palette[k][0], palette[k][1], palette[k][2]);
        pls.init();
        if (!g_plplot_error.empty())
            throw IoError("chart " + path +
                          ": PLplot could not start its PNG driver (pngcairo; Debian package "
                          "plplot-driver-cairo): " +
                          g_plplot_error);
        pls.schr(0.0, 1.1);
        pls.col0(1);
        pls.env(xr.lo, xr.hi, yr.lo, yr.hi, 0, (c.log_x ? 10 : 0) + (c.log_y ? 20 : 0));
        pls.lab(c.x_label.c_str(), c.y_label.c_str(), c.title.c_str());

        const auto n = static_cast<PLINT>(c.series.size());
        std::vector<PLINT> opts(c.series.size()), colors(c.series.size()), text_colors(c.series.size(), 1),
            styles(c.series.size()), symbol_numbers(c.series.size(), 3);
        std::vector<PLFLT> widths(c.series.size(), 2.0), symbol_scales(c.series.size(), 1.0);
        std::vector<const char*> labels(c.series.size()), symbols(c.series.size(), "#(728)");
        for (std::size_t k = 0; k < c.series.size(); ++k) {
            const ChartSeries& s = c.series[k];
            std::vector<PLFLT> x, y;
            for (std::size_t i = 0; i < s.x.size(); ++i) {
                if (!usable(s.x[i], c.log_x) || !usable(s.y[i], c.log_y)) continue;
                x.push_back(c.log_x ? std::log10(s.x[i]) : s.x[i]);
                y.push_back(c.log_y ? std::log10(s.y[i]) : s.y[i]);
            }
            const PLINT color = 2 + static_cast<PLINT>(k % 6);
            colors[k] = color;
            labels[k] = s.label.c_str();
            const bool line = s.style != ChartSeries::Style::Points,
                       points = s.style == ChartSeries::Style::Points || s.style == ChartSeries::Style::LinesAndPoints;
            styles[k] = s.style == ChartSeries::Style::DashedLine ? 2 : 1;
            opts[k] = (line ? PL_LEGEND_LINE : 0) | (points ? PL_LEGEND_SYMBOL : 0);
            pls.col0(color);
            pls.width(2.0);
            if (line && x.size() > 1) {
                pls.lsty(styles[k]);
                pls.line(static_cast<PLINT>(x.size()), x.data(), y.data());
                pls.lsty(1);
            }
            if (points)
                pls.string(static_cast<PLINT>(x.size()), x.data(), y.data(), "#(728)");  // a marker (Hershey glyph 728)
        }
        pls.width(1.0);
        pls.col0(1);
        PLFLT lw = 0.0, lh = 0.0;
        pls.legend(&lw, &lh, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
                   (c.legend == Chart::Legend::TopLeft ? PL_POSITION_TOP | PL_POSITION_LEFT
                                                       : PL_POSITION_BOTTOM | PL_POSITION_RIGHT) |
                       PL_POSITION_INSIDE,
                   0.02, 0.02, 0.1, 0, 1, 1, 0, 0, n, opts.data(), 1.0, 0.9, 2.0, 0.0, text_colors.data(),
                   labels.data(), nullptr, nullptr, nullptr, nullptr, colors.data(), styles.data(), widths.data(),
                   colors.data(), symbol_scales.data(), symbol_numbers.data(), symbols.data());
    }  // plstream's destructor ends the page and writes the file
    std::error_code ec;
    if (!std::filesystem::exists(tmp, ec) || std::filesystem::file_size(tmp, ec) == 0)
        throw IoError("chart " + path + ": PLplot wrote nothing" +
                      (g_plplot_error.empty() ? "" : ": " + g_plplot_error));
    copy_mode(target, tmp);
    std::filesystem::rename(tmp, target, ec);
    if (ec) throw IoError("chart " + path + ": cannot move it into place: " + ec.message());
    guard.release();
}

}  // namespace cratersim::render
