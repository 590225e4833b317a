// SPDX-License-Identifier: MIT
// Charts (x-y line and point plots with axes, units and a legend) written as PNG through PLplot's
// cairo driver. PLplot stays inside chart.cpp.
#pragma once

#include <string>
#include <vector>

namespace cratersim::render {

struct ChartSeries {
    enum class Style { LinesAndPoints, Line, DashedLine, Points };
    std::string label;  ///< legend text
    std::vector<double> x, y;  ///< same length; on a log axis, values <= 0 are left out
    Style style = Style::LinesAndPoints;
};

struct Chart {
    std::string title;
    std::string x_label, y_label;  ///< with units, e.g. "awake grains / all grains"
    bool log_x = false, log_y = false;
    enum class Legend { TopLeft, BottomRight } legend = Legend::TopLeft;  ///< inside the plot box
    std::vector<ChartSeries> series;
    int width_px = 960, height_px = 640;
};

/// Draws `chart` into the PNG file `path` (written whole or not at all: through a temporary file
/// beside it). The axis ranges cover every series with a margin.
/// \throws InputError for an empty chart or series of unequal lengths; IoError when the file
///         cannot be written or PLplot's PNG driver is missing.
void write_chart_png(const Chart& chart, const std::string& path);

}  // namespace cratersim::render
