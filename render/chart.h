// SPDX-License-Identifier: MIT
// Charts (x-y line and point plots with axes, units and a legend) written as PNG through PLplot's
// cairo driver, and figures of several panels (markers by shape and colour, category axes, heat-map
// tables) as PNG or SVG. PLplot stays inside chart.cpp.
#pragma once

#include <string>
#include <utility>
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

// Figures: one or more panels on a page, with a shared legend beside them (never over the data),
// a footer (case count, notes) and the command that made them in the file's metadata.
//
// Text fields are UTF-8 with two marks: `_{...}` for a subscript and `^{...}` for a superscript
// ("L_{x}/L_{z}", "D_{p}^{2/3}").

/// A point marker's shape.
enum class Marker { Circle, Square, TriangleUp, TriangleDown, Diamond, Star, OpenCircle, OpenSquare, Cross, None };

/// The colours of a figure, by index (`FigureSeries::color`); text and axes are black.
inline constexpr int kFigurePaletteSize = 10;

struct FigureSeries {
    std::string label;  ///< legend text, when the panel's series make the legend; empty: left out
    std::vector<double> x, y;  ///< same length; on a log axis, values <= 0 are left out
    Marker marker = Marker::Circle;  ///< Marker::None: no points
    bool line = false;  ///< joins the points in their order
    bool dashed = false;
    int color = 0;  ///< palette index [0, kFigurePaletteSize); -1: grey
    double marker_scale = 1.0;
};

/// A table cell of a heat-map panel: at column `col`, row `row` (from the bottom), shaded by
/// `weight` in [0, 1], with `text` in it.
struct FigureCell {
    int col = 0, row = 0;
    double weight = 0.0;
    std::string text;
};

struct FigurePanel {
    std::string title;
    std::string x_label, y_label;  ///< with units, e.g. "H (m)"
    bool log_x = false, log_y = false;
    /// Categories on an axis instead of numbers: category k sits at the value k.
    std::vector<std::string> x_categories, y_categories;
    std::vector<FigureSeries> series;
    std::vector<FigureCell> cells;  ///< a heat map on the category grid (x_ and y_categories)
    /// Horizontal reference lines (grey, dashed), e.g. y = 0.
    std::vector<double> y_references;
    /// Horizontal bands (y from, y to) shaded light grey under the data, e.g. a tolerance.
    std::vector<std::pair<double, double>> y_bands;
    std::vector<std::string> notes;  ///< drawn inside the panel, top left (e.g. "too few cases: ...")
};

/// A legend line: a marker and/or line in a colour, or a heading (marker None, no line).
struct LegendEntry {
    std::string label;
    Marker marker = Marker::None;
    bool line = false, dashed = false;
    int color = 0;  ///< palette index; -1: grey; -2: black
};

struct Figure {
    std::string title;
    std::vector<FigurePanel> panels;
    int columns = 0;  ///< panels per row; 0: up to 3
    /// The legend beside the panels; empty: the labelled series of the panels.
    std::vector<LegendEntry> legend;
    std::vector<std::string> footer;  ///< lines under the panels ("N = 12 cases", notes)
    /// Text metadata of the file (key, value), e.g. {"Comment", command line}: PNG text chunks
    /// (tEXt, iTXt where not Latin-1 ASCII), SVG <title> (key "Title") and <desc> (the others).
    std::vector<std::pair<std::string, std::string>> metadata;
    int width_px = 1280, height_px = 800;
};

/// `text` broken at spaces into lines of at most `width` shown characters (the marks `_{`, `^{`,
/// `}` and UTF-8 continuation bytes not counted); every line after the first begins with `indent`.
/// A word longer than `width` keeps a line of its own. For legend labels and footer notes.
std::vector<std::string> wrap_text(const std::string& text, std::size_t width, const std::string& indent);

/// Draws `figure` into `path`, PNG or SVG by its extension (.png, .svg), written whole or not at
/// all (through a temporary file beside it).
/// \throws InputError for a figure without panels, series of unequal lengths or another extension;
///         IoError when the file cannot be written or PLplot's cairo driver is missing.
void write_figure(const Figure& figure, const std::string& path);

/// The text chunks (tEXt, iTXt, uncompressed) of a PNG file, in file order.
/// \throws IoError when the file cannot be read or is no PNG.
std::vector<std::pair<std::string, std::string>> read_png_text(const std::string& path);

/// Inserts text chunks (key, value) after the PNG header chunk of `png` (the file's bytes).
/// \throws IoError when `png` is no PNG.
std::string add_png_text(const std::string& png, const std::vector<std::pair<std::string, std::string>>& text);

}  // namespace cratersim::render
