// SPDX-License-Identifier: MIT
#include "render/chart.h"

#include <plplot/plstream.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <mutex>
#include <sstream>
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

// The data range, widened by `margin` of it on each side (on a log axis: in decades), never empty.
void pad(Range& r, bool log, double margin = 0.05)
{
    if (r.hi == r.lo) {
        const double w = log ? 0.5 : (r.lo == 0.0 ? 1.0 : 0.1 * std::abs(r.lo));
        r.lo -= w;
        r.hi += w;
        return;
    }
    const double m = margin * (r.hi - r.lo);
    r.lo -= m;
    r.hi += m;
}

bool usable(double v, bool log) { return std::isfinite(v) && (!log || v > 0.0); }

std::string read_bytes(const std::string& path);
void write_bytes(const std::string& path, const std::string& bytes);

/// One PLplot page written whole or not at all: a stream on `device` into a temporary beside
/// `path` (links followed), `palette` before PLplot starts (cmap0 must be set then), `draw`
/// after, `rewrite` over the file's bytes once PLplot has written them (may be empty), then the
/// temporary moved over the file. One stream at a time (PLplot's global state). `what` names
/// the file in messages ("chart", "figure").
void plot_page(const std::string& what, const std::string& path, const char* device, int width_px, int height_px,
               const std::function<void(plstream&)>& palette, const std::function<void(plstream&)>& draw,
               const std::function<std::string(const std::string&)>& rewrite = {})
{
    const std::string target = resolve_links(path);
    const std::string tmp = temporary_path(target);
    Temporary guard(tmp);
    {
        std::lock_guard<std::mutex> lock(g_plplot);
        g_plplot_error.clear();
        plstream pls;
        pls.sexit(on_plplot_error);
        pls.sdev(device);
        pls.sfnam(tmp.c_str());
        pls.spage(0.0, 0.0, width_px, height_px, 0, 0);
        palette(pls);
        pls.init();
        if (!g_plplot_error.empty())
            throw IoError(what + " " + path + ": PLplot could not start its driver (" + device +
                          "; Debian package plplot-driver-cairo): " + g_plplot_error);
        draw(pls);
    }  // plstream's destructor ends the page and writes the file
    std::error_code ec;
    if (!std::filesystem::exists(tmp, ec) || std::filesystem::file_size(tmp, ec) == 0)
        throw IoError(what + " " + path + ": PLplot wrote nothing" +
                      (g_plplot_error.empty() ? "" : ": " + g_plplot_error));
    if (rewrite) {
        try {
            write_bytes(tmp, rewrite(read_bytes(tmp)));
        } catch (const IoError& e) {
            throw IoError(what + " " + path + ": " + e.what());
        }
    }
    copy_mode(target, tmp);
    std::filesystem::rename(tmp, target, ec);
    if (ec) throw IoError(what + " " + path + ": cannot move it into place: " + ec.message());
    guard.release();
}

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

    const auto palette = [](plstream& pls) {
        pls.scolbg(255, 255, 255);
        // Palette: 0 background, 1 axes and text (black), then the series' colours.
        pls.scol0(1, 0, 0, 0);
        const int colours[][3] = {{31, 119, 180},  {214, 39, 40},  {44, 160, 44},
                                  {148, 103, 189}, {255, 127, 14}, {127, 127, 127}};
        for (int k = 0; k < 6; ++k) pls.scol0(2 + k, colours[k][0], colours[k][1], colours[k][2]);
    };
    plot_page("chart", path, "pngcairo", c.width_px, c.height_px, palette, [&](plstream& pls) {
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
    });
}

namespace {

// ---- Figures ---------------------------------------------------------------------------------

// cmap0 of a figure: 0 background (white), 1 text and axes (black), 2 grey, 3.. the palette,
// then a scratch entry (heat-map cells), the notes' dark red and the light grey of grid lines.
// Text and marker heights relative to PLplot's default (about 20 px on a 1280 x 800 cairo page).
constexpr double kTextScale = 0.62, kMarkerScale = 0.75, kTitleScale = 0.95;
constexpr int kBlack = 1, kGrey = 2, kPaletteStart = 3, kScratch = kPaletteStart + kFigurePaletteSize,
              kNoteRed = kScratch + 1, kColours = kNoteRed + 1;
constexpr std::array<std::array<int, 3>, kFigurePaletteSize> kPalette{{{31, 119, 180},
                                                                       {214, 39, 40},
                                                                       {44, 160, 44},
                                                                       {255, 127, 14},
                                                                       {148, 103, 189},
                                                                       {140, 86, 75},
                                                                       {227, 119, 194},
                                                                       {23, 190, 207},
                                                                       {188, 189, 34},
                                                                       {0, 0, 0}}};

PLINT colour_index(int c)
{
    if (c == -2) return kBlack;
    if (c < 0) return kGrey;
    return kPaletteStart + static_cast<PLINT>(c % kFigurePaletteSize);
}

// Filled shapes from DejaVu Sans (cairo finds it through fontconfig), centred by PLplot.
const char* glyph(Marker m)
{
    switch (m) {
        case Marker::Circle: return "\u25CF";
        case Marker::Square: return "\u25A0";
        case Marker::TriangleUp: return "\u25B2";
        case Marker::TriangleDown: return "\u25BC";
        case Marker::Diamond: return "\u25C6";
        case Marker::Star: return "\u2605";
        case Marker::OpenCircle: return "\u25CB";
        case Marker::OpenSquare: return "\u25A1";
        case Marker::Cross: return "\u00D7";
        case Marker::None: break;
    }
    return "";
}

/// Our text marks (`_{...}`, `^{...}`) as PLplot escapes; a literal '#' doubled.
std::string pl_text(const std::string& s)
{
    std::string out;
    std::vector<char> open;  // the marks whose '}' is still to come
    for (std::size_t i = 0; i < s.size(); ++i) {
        const char c = s[i];
        if ((c == '_' || c == '^') && i + 1 < s.size() && s[i + 1] == '{') {
            out += c == '_' ? "#d" : "#u";
            open.push_back(c);
            ++i;
        } else if (c == '}' && !open.empty()) {
            out += open.back() == '_' ? "#u" : "#d";
            open.pop_back();
        } else if (c == '#') {
            out += "##";
        } else {
            out += c;
        }
    }
    for (auto it = open.rbegin(); it != open.rend(); ++it) out += *it == '_' ? "#u" : "#d";
    return out;
}

/// The length of `s` in characters on the page (UTF-8 code points, marks not counted).
std::size_t shown_length(const std::string& s)
{
    std::size_t n = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
        const auto u = static_cast<unsigned char>(s[i]);
        if ((u & 0xC0) == 0x80 || s[i] == '{' || s[i] == '}') continue;
        if ((s[i] == '_' || s[i] == '^') && i + 1 < s.size() && s[i + 1] == '{') continue;
        ++n;
    }
    return n;
}

struct Axes {
    Range x, y;
};

/// Entries whose label is longer than `max_chars` shown characters, broken at spaces: the entry
/// with the first line, then each further line as a heading (no key) under it, indented.
std::vector<LegendEntry> wrapped_legend(const std::vector<LegendEntry>& entries, std::size_t max_chars)
{
    std::vector<LegendEntry> out;
    for (const LegendEntry& e : entries) {
        const std::vector<std::string> lines = wrap_text(e.label, max_chars, "  ");
        LegendEntry first = e;
        first.label = lines.front();
        out.push_back(first);
        for (std::size_t k = 1; k < lines.size(); ++k)
            out.push_back(LegendEntry{lines[k], Marker::None, false, false, e.color});  // a heading: no key
    }
    return out;
}

Axes panel_axes(const FigurePanel& p)
{
    Axes a;
    const bool cx = !p.x_categories.empty(), cy = !p.y_categories.empty();
    for (const FigureSeries& s : p.series)
        for (std::size_t i = 0; i < s.x.size(); ++i) {
            if (!usable(s.x[i], p.log_x && !cx) || !usable(s.y[i], p.log_y && !cy)) continue;
            a.x.add(p.log_x && !cx ? std::log10(s.x[i]) : s.x[i]);
            a.y.add(p.log_y && !cy ? std::log10(s.y[i]) : s.y[i]);
        }
    if (a.x.valid()) {
        for (double r : p.y_references)
            if (usable(r, p.log_y && !cy)) a.y.add(p.log_y && !cy ? std::log10(r) : r);
        for (const auto& [lo, hi] : p.y_bands)
            for (double r : {lo, hi})
                if (usable(r, p.log_y && !cy)) a.y.add(p.log_y && !cy ? std::log10(r) : r);
    }
    if (cx) a.x = Range{-0.5, static_cast<double>(p.x_categories.size()) - 0.5};
    if (cy) a.y = Range{-0.5, static_cast<double>(p.y_categories.size()) - 0.5};
    if (!a.x.valid()) a.x = Range{0.0, 1.0};
    else if (!cx) pad(a.x, p.log_x, 0.08);
    if (!a.y.valid()) a.y = Range{0.0, 1.0};
    else if (!cy) pad(a.y, p.log_y, 0.08);
    return a;
}

/// Labels of a log axis spanning [lo, hi] decades at 1, 2, 5 (or finer) x 10^k: PLplot labels
/// only the decades, none at all on an axis shorter than one. Empty for 3 decades or more.
std::vector<std::pair<double, std::string>> log_labels(double lo, double hi)
{
    std::vector<std::pair<double, std::string>> out;
    if (hi - lo >= 3.0) return out;
    for (const std::vector<int>& mantissas :
         {std::vector<int>{1, 2, 5}, std::vector<int>{1, 2, 3, 5}, std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8, 9}}) {
        out.clear();
        for (int k = static_cast<int>(std::floor(lo)); k <= static_cast<int>(std::ceil(hi)); ++k)
            for (int m : mantissas) {
                const double v = m * std::pow(10.0, k), l = std::log10(v);
                if (l < lo || l > hi) continue;
                char text[32];
                std::snprintf(text, sizeof text, "%g", v);
                out.emplace_back((l - lo) / (hi - lo), text);
            }
        if (out.size() >= 3) return out;
    }
    if (out.size() < 2) {  // a range within one mantissa step: its ends
        out.clear();
        for (double l : {lo, hi}) {
            char text[32];
            std::snprintf(text, sizeof text, "%.3g", std::pow(10.0, l));
            out.emplace_back(l == lo ? 0.0 : 1.0, text);
        }
    }
    return out;
}

void draw_panel(plstream& pls, const FigurePanel& p, double vx0, double vx1, double vy0, double vy1)
{
    const bool cx = !p.x_categories.empty(), cy = !p.y_categories.empty();
    const bool lx = p.log_x && !cx, ly = p.log_y && !cy;
    const Axes a = panel_axes(p);
    pls.vpor(vx0, vx1, vy0, vy1);
    pls.wind(a.x.lo, a.x.hi, a.y.lo, a.y.hi);

    for (const FigureCell& c : p.cells) {
        const double w = std::clamp(c.weight, 0.0, 1.0);
        const auto& hot = kPalette[0];
        pls.scol0(kScratch, static_cast<PLINT>(std::lround(255 - w * (255 - hot[0]))),
                  static_cast<PLINT>(std::lround(255 - w * (255 - hot[1]))),
                  static_cast<PLINT>(std::lround(255 - w * (255 - hot[2]))));
        PLFLT xs[4] = {c.col - 0.5, c.col + 0.5, c.col + 0.5, c.col - 0.5};
        PLFLT ys[4] = {c.row - 0.5, c.row - 0.5, c.row + 0.5, c.row + 0.5};
        pls.col0(kScratch);
        pls.fill(4, xs, ys);
        pls.col0(kGrey);
        PLFLT bx[5] = {xs[0], xs[1], xs[2], xs[3], xs[0]}, by[5] = {ys[0], ys[1], ys[2], ys[3], ys[0]};
        pls.line(5, bx, by);
        pls.col0(w > 0.55 ? 0 : kBlack);
        pls.ptex(c.col, c.row, 1.0, 0.0, 0.5, pl_text(c.text).c_str());
    }

    for (const auto& [lo, hi] : p.y_bands) {
        if (!usable(lo, ly) || !usable(hi, ly)) continue;
        const double y0 = ly ? std::log10(lo) : lo, y1 = ly ? std::log10(hi) : hi;
        PLFLT xs[4] = {a.x.lo, a.x.hi, a.x.hi, a.x.lo};
        PLFLT ys[4] = {y0, y0, y1, y1};
        pls.scol0(kScratch, 228, 228, 228);
        pls.col0(kScratch);
        pls.fill(4, xs, ys);
    }

    pls.col0(kGrey);
    pls.lsty(2);
    for (double r : p.y_references) {
        if (!usable(r, ly)) continue;
        const double v = ly ? std::log10(r) : r;
        PLFLT x[2] = {a.x.lo, a.x.hi}, y[2] = {v, v};
        pls.line(2, x, y);
    }
    pls.lsty(1);

    for (const FigureSeries& s : p.series) {
        std::vector<PLFLT> x, y;
        for (std::size_t i = 0; i < s.x.size(); ++i) {
            if (!usable(s.x[i], lx) || !usable(s.y[i], ly)) continue;
            x.push_back(lx ? std::log10(s.x[i]) : s.x[i]);
            y.push_back(ly ? std::log10(s.y[i]) : s.y[i]);
        }
        if (x.empty()) continue;
        pls.col0(colour_index(s.color));
        if (s.line && x.size() > 1) {
            pls.width(1.5);
            pls.lsty(s.dashed ? 2 : 1);
            pls.line(static_cast<PLINT>(x.size()), x.data(), y.data());
            pls.lsty(1);
            pls.width(1.0);
        }
        if (s.marker != Marker::None) {
            pls.schr(0.0, kMarkerScale * s.marker_scale);
            pls.string(static_cast<PLINT>(x.size()), x.data(), y.data(), glyph(s.marker));
            pls.schr(0.0, kTextScale);
        }
    }

    pls.col0(kBlack);
    const auto x_log_labels = lx ? log_labels(a.x.lo, a.x.hi) : std::vector<std::pair<double, std::string>>{};
    const auto y_log_labels = ly ? log_labels(a.y.lo, a.y.hi) : std::vector<std::pair<double, std::string>>{};
    pls.box(cx   ? "bc"
            : lx ? (x_log_labels.empty() ? "bcnstl" : "bcstl")
                 : "bcnst",
            0.0, 0,
            cy   ? "bc"
            : ly ? (y_log_labels.empty() ? "bcnstvl" : "bcstvl")
                 : "bcnstv",
            0.0, 0);
    for (const auto& [pos, text] : x_log_labels) pls.mtex("b", 1.5, pos, 0.5, text.c_str());
    std::size_t y_label_chars = 6;
    for (const auto& [pos, text] : y_log_labels) {
        pls.mtex("lv", 0.7, pos, 1.0, text.c_str());
        y_label_chars = std::max(y_label_chars, text.size());
    }
    std::size_t x_label_lines = 1;  // category labels may have several lines ('\n')
    if (cx)
        for (std::size_t k = 0; k < p.x_categories.size(); ++k) {
            std::istringstream lines(p.x_categories[k]);
            std::size_t i = 0;
            for (std::string l; std::getline(lines, l); ++i)
                pls.mtex("b", 1.5 + 1.3 * static_cast<double>(i),
                         (static_cast<double>(k) + 0.5) / static_cast<double>(p.x_categories.size()), 0.5,
                         pl_text(l).c_str());
            x_label_lines = std::max(x_label_lines, i);
        }
    if (cy) {
        y_label_chars = 0;
        for (std::size_t k = 0; k < p.y_categories.size(); ++k) {
            pls.mtex("lv", 0.8, (static_cast<double>(k) + 0.5) / static_cast<double>(p.y_categories.size()), 1.0,
                     pl_text(p.y_categories[k]).c_str());
            y_label_chars = std::max(y_label_chars, shown_length(p.y_categories[k]));
        }
    }
    pls.mtex("b", cx ? 2.0 + 1.3 * static_cast<double>(x_label_lines) : 3.2, 0.5, 0.5, pl_text(p.x_label).c_str());
    pls.mtex("l", cy || !y_log_labels.empty() ? 1.6 + 0.75 * static_cast<double>(y_label_chars) : 5.0, 0.5, 0.5,
             pl_text(p.y_label).c_str());
    if (!p.title.empty()) pls.mtex("t", 1.3, 0.5, 0.5, pl_text(p.title).c_str());
    pls.col0(kNoteRed);
    for (std::size_t k = 0; k < p.notes.size(); ++k)
        pls.mtex("t", -1.5 - 1.4 * static_cast<double>(k), 0.02, 0.0, pl_text(p.notes[k]).c_str());
    pls.col0(kBlack);
}

void draw_legend(plstream& pls, const std::vector<LegendEntry>& entries, double vx0, double vx1, double vy0, double vy1)
{
    if (entries.empty()) return;
    pls.vpor(vx0, vx1, vy0, vy1);
    pls.wind(0.0, 1.0, 0.0, 1.0);
    const std::size_t n = entries.size();
    std::vector<PLINT> opts(n), text_colors(n, kBlack), colors(n), styles(n, 1), symbol_numbers(n, 1);
    std::vector<PLFLT> widths(n, 1.5), symbol_scales(n, 0.9);
    std::vector<std::string> texts(n);
    std::vector<const char*> labels(n), symbols(n);
    for (std::size_t k = 0; k < n; ++k) {
        const LegendEntry& e = entries[k];
        const bool heading = e.marker == Marker::None && !e.line;
        opts[k] = heading ? PL_LEGEND_NONE
                          : (e.line ? PL_LEGEND_LINE : 0) | (e.marker != Marker::None ? PL_LEGEND_SYMBOL : 0);
        colors[k] = colour_index(e.color);
        styles[k] = e.dashed ? 2 : 1;
        texts[k] = pl_text(e.label);
        labels[k] = texts[k].c_str();
        symbols[k] = e.marker == Marker::None ? "" : glyph(e.marker);
    }
    PLFLT lw = 0.0, lh = 0.0;
    pls.legend(&lw, &lh, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
               PL_POSITION_TOP | PL_POSITION_LEFT | PL_POSITION_INSIDE, 0.0, 0.0, 0.12, 0, 1, 1, 0, 0,
               static_cast<PLINT>(n), opts.data(), 0.8, kTextScale, 2.0, 0.0, text_colors.data(), labels.data(),
               nullptr, nullptr, nullptr, nullptr, colors.data(), styles.data(), widths.data(), colors.data(),
               symbol_scales.data(), symbol_numbers.data(), symbols.data());
}

std::vector<LegendEntry> series_legend(const Figure& f)
{
    std::vector<LegendEntry> out;
    for (const FigurePanel& p : f.panels)
        for (const FigureSeries& s : p.series) {
            if (s.label.empty()) continue;
            const bool seen =
                std::any_of(out.begin(), out.end(), [&](const LegendEntry& e) { return e.label == s.label; });
            if (!seen) out.push_back({s.label, s.marker, s.line, s.dashed, s.color});
        }
    return out;
}

std::string read_bytes(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError("cannot read " + path);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_bytes(const std::string& path, const std::string& bytes)
{
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw IoError("cannot write " + path);
}

std::uint32_t crc32(const std::string& bytes)
{
    static const std::array<std::uint32_t, 256> kTable = [] {
        std::array<std::uint32_t, 256> t{};
        for (std::uint32_t n = 0; n < 256; ++n) {
            std::uint32_t c = n;
            for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
            t[n] = c;
        }
        return t;
    }();
    std::uint32_t c = 0xFFFFFFFFu;
    for (char ch : bytes) c = kTable[(c ^ static_cast<unsigned char>(ch)) & 0xFFu] ^ (c >> 8);
    return c ^ 0xFFFFFFFFu;
}

std::string be32(std::uint32_t v)
{
    return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8), static_cast<char>(v)};
}

std::uint32_t read_be32(const std::string& s, std::size_t at)
{
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 4; ++k) v = (v << 8) | static_cast<unsigned char>(s[at + k]);
    return v;
}

constexpr std::string_view kPngSignature{"\x89PNG\r\n\x1a\n", 8};

std::string xml_escaped(const std::string& s)
{
    std::string out;
    for (char c : s) {
        const auto u = static_cast<unsigned char>(c);
        if (c == '&') out += "&amp;";
        else if (c == '<') out += "&lt;";
        else if (c == '>') out += "&gt;";
        else if (u < 0x20 && c != '\n' && c != '\t') out += ' ';
        else out += c;
    }
    return out;
}

std::string add_svg_text(const std::string& svg, const std::vector<std::pair<std::string, std::string>>& text)
{
    const std::size_t open = svg.find("<svg");
    const std::size_t end = open == std::string::npos ? open : svg.find('>', open);
    if (end == std::string::npos) throw IoError("PLplot's SVG has no <svg> element");
    std::string title, desc;
    for (const auto& [k, v] : text) {
        if (k == "Title") title = v;
        else desc += (desc.empty() ? "" : "\n") + k + ": " + v;
    }
    std::string add = "\n";
    if (!title.empty()) add += "<title>" + xml_escaped(title) + "</title>\n";
    if (!desc.empty()) add += "<desc>" + xml_escaped(desc) + "</desc>\n";
    return svg.substr(0, end + 1) + add + svg.substr(end + 1);
}

}  // namespace

std::string add_png_text(const std::string& png, const std::vector<std::pair<std::string, std::string>>& text)
{
    // The signature, then IHDR (length 13): text chunks may go anywhere after it, before IEND.
    if (png.size() < 33 || png.compare(0, 8, kPngSignature) != 0 || png.compare(12, 4, "IHDR") != 0)
        throw IoError("not a PNG file");
    std::string chunks;
    for (const auto& [key, value] : text) {
        std::string k;  // keywords: 1 to 79 printable Latin-1 characters
        for (char c : key)
            if (c >= 0x20 && c < 0x7f && k.size() < 79) k += c;
        if (k.empty()) continue;
        std::string v;
        bool ascii = true;
        for (char c : value) {
            const auto u = static_cast<unsigned char>(c);
            if (u >= 0x80) ascii = false;
            v += (u < 0x20 && c != '\n') || u == 0x7f ? ' ' : c;
        }
        // tEXt is Latin-1; UTF-8 text goes in an uncompressed iTXt (no language, no translation).
        const std::string type = ascii ? "tEXt" : "iTXt";
        const std::string data = ascii ? k + '\0' + v : k + std::string("\0\0\0\0\0", 5) + v;
        const std::string body = type + data;
        chunks += be32(static_cast<std::uint32_t>(data.size())) + body + be32(crc32(body));
    }
    return png.substr(0, 33) + chunks + png.substr(33);
}

std::vector<std::pair<std::string, std::string>> read_png_text(const std::string& path)
{
    const std::string png = read_bytes(path);
    if (png.size() < 8 || png.compare(0, 8, kPngSignature) != 0) throw IoError(path + ": not a PNG file");
    std::vector<std::pair<std::string, std::string>> out;
    for (std::size_t at = 8; at + 12 <= png.size();) {
        const std::uint32_t length = read_be32(png, at);
        if (length > png.size() - at - 12) throw IoError(path + ": truncated PNG chunk");
        const std::string type = png.substr(at + 4, 4), data = png.substr(at + 8, length);
        const std::size_t zero = data.find('\0');
        if (type == "tEXt" && zero != std::string::npos) {
            out.emplace_back(data.substr(0, zero), data.substr(zero + 1));
        } else if (type == "iTXt" && zero != std::string::npos && zero + 2 < data.size() && data[zero + 1] == '\0') {
            const std::size_t lang = data.find('\0', zero + 3);
            const std::size_t translated = lang == std::string::npos ? lang : data.find('\0', lang + 1);
            if (translated != std::string::npos) out.emplace_back(data.substr(0, zero), data.substr(translated + 1));
        }
        if (type == "IEND") break;
        at += 12 + length;
    }
    return out;
}

std::vector<std::string> wrap_text(const std::string& text, std::size_t width, const std::string& indent)
{
    std::vector<std::string> lines;
    std::string line;
    bool fresh = true;  // nothing but the indent on the line yet
    std::size_t start = 0;
    while (start <= text.size()) {
        std::size_t end = text.find(' ', start);
        if (end == std::string::npos) end = text.size();
        const std::string word = text.substr(start, end - start);
        if (!fresh && shown_length(line) + 1 + shown_length(word) > width) {
            lines.push_back(line);
            line = indent;
            fresh = true;
        }
        line += (fresh ? "" : " ") + word;
        fresh = false;
        start = end + 1;
    }
    lines.push_back(line);
    return lines;
}

void write_figure(const Figure& f, const std::string& path)
{
    const std::string ext = std::filesystem::path(path).extension().string();
    if (ext != ".png" && ext != ".svg")
        throw InputError("figure " + path + ": unknown file type '" + ext + "' (allowed .png, .svg)");
    if (f.panels.empty()) throw InputError("figure " + path + ": no panel to draw");
    for (const FigurePanel& p : f.panels)
        for (const FigureSeries& s : p.series)
            if (s.x.size() != s.y.size())
                throw InputError("figure " + path + ": series '" + s.label + "' has " + std::to_string(s.x.size()) +
                                 " x and " + std::to_string(s.y.size()) + " y values");
    const std::vector<LegendEntry> entries = f.legend.empty() ? series_legend(f) : f.legend;

    const auto palette = [](plstream& pls) {
        pls.scmap0n(16);
        pls.scolbg(255, 255, 255);
        pls.scol0(kBlack, 0, 0, 0);
        pls.scol0(kGrey, 150, 150, 150);
        for (int k = 0; k < kFigurePaletteSize; ++k)
            pls.scol0(kPaletteStart + k, kPalette[k][0], kPalette[k][1], kPalette[k][2]);
        pls.scol0(kNoteRed, 170, 20, 20);
        static_assert(kColours <= 16);
    };
    const auto draw = [&](plstream& pls) {
        pls.adv(0);
        pls.col0(kBlack);

        // The page: title on top, panels in a grid, the legend on the right, the footer below.
        // The legend's column: as wide as its longest line (about 9.5 px a character, 120 px of key and
        // margins), at most 0.4 of the page; longer labels go on over lines of their own.
        const double legend_max_w = 0.4;
        const auto max_chars = static_cast<std::size_t>(std::max(8.0, (legend_max_w * f.width_px - 120.0) / 9.5));
        const std::vector<LegendEntry> legend = wrapped_legend(entries, max_chars);
        std::size_t legend_chars = 0;
        for (const LegendEntry& e : legend) legend_chars = std::max(legend_chars, shown_length(e.label));
        const double legend_w =
            legend.empty()
                ? 0.0
                : std::clamp((120.0 + 9.5 * static_cast<double>(legend_chars)) / f.width_px, 0.14, legend_max_w);
        const double bottom = 0.03 + 0.026 * static_cast<double>(f.footer.size());
        const double top = f.title.empty() ? 0.98 : 0.93;
        const int n = static_cast<int>(f.panels.size());
        const int cols = f.columns > 0 ? std::min(f.columns, n) : std::min(n, 3);
        const int rows = (n + cols - 1) / cols;
        const double cell_w = (1.0 - legend_w) / cols, cell_h = (top - bottom) / rows;
        for (int k = 0; k < n; ++k) {
            const FigurePanel& p = f.panels[static_cast<std::size_t>(k)];
            std::size_t cat_chars = 0;
            for (const std::string& c : p.y_categories) cat_chars = std::max(cat_chars, shown_length(c));
            // Room for the y labels: categories, or log-axis labels longer than the 6 characters
            // the default margin holds (e.g. 0.000258), so that the axis title is not cut off.
            std::size_t tick_chars = 6;
            if (p.log_y && p.y_categories.empty()) {
                const Axes a = panel_axes(p);
                for (const auto& [pos, text] : log_labels(a.y.lo, a.y.hi))
                    tick_chars = std::max(tick_chars, text.size());
            }
            const double left = p.y_categories.empty() ? 0.075 + 0.0095 * static_cast<double>(tick_chars - 6)
                                                       : 0.04 + 0.0075 * static_cast<double>(cat_chars);
            const double x0 = cell_w * (k % cols), y1 = top - cell_h * (k / cols);
            pls.schr(0.0, kTextScale);
            draw_panel(pls, p, x0 + left, x0 + cell_w - 0.02, y1 - cell_h + 0.085, y1 - 0.045);
        }
        pls.schr(0.0, kTextScale);
        draw_legend(pls, legend, 1.0 - legend_w + 0.01, 0.995, bottom + 0.05, top - 0.045);

        pls.vpor(0.0, 1.0, 0.0, 1.0);
        pls.wind(0.0, 1.0, 0.0, 1.0);
        pls.col0(kBlack);
        if (!f.title.empty()) {
            pls.schr(0.0, kTitleScale);
            pls.ptex(0.5, 0.965, 1.0, 0.0, 0.5, pl_text(f.title).c_str());
        }
        pls.schr(0.0, kTextScale);
        for (std::size_t k = 0; k < f.footer.size(); ++k) {
            pls.col0(k == 0 ? kBlack : kNoteRed);
            pls.ptex(0.01, bottom - 0.014 - 0.026 * static_cast<double>(k), 1.0, 0.0, 0.0,
                     pl_text(f.footer[k]).c_str());
        }
    };
    std::function<std::string(const std::string&)> rewrite;
    if (!f.metadata.empty())
        rewrite = [&](const std::string& bytes) {
            return ext == ".png" ? add_png_text(bytes, f.metadata) : add_svg_text(bytes, f.metadata);
        };
    plot_page("figure", path, ext == ".png" ? "pngcairo" : "svgcairo", f.width_px, f.height_px, palette, draw, rewrite);
}

}  // namespace cratersim::render
