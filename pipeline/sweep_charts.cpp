// SPDX-License-Identifier: MIT
#include "pipeline/sweep_charts.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <set>

#include "core/errors.h"
#include "core/format.h"
#include "core/scene.h"

namespace cratersim::pipeline {

using render::Figure;
using render::FigurePanel;
using render::FigureSeries;
using render::LegendEntry;
using render::Marker;

namespace {

std::string joined(const std::vector<std::string>& names, const std::string& sep = ", ")
{
    std::string out;
    for (const std::string& n : names) out += (out.empty() ? "" : sep) + n;
    return out;
}

InputError summary_error(const std::string& path, int line, const std::string& column, const std::string& message)
{
    return InputError(std::vector<Diagnostic>{Diagnostic{path, line, column, message}});
}

}  // namespace

// ---- The summary ----------------------------------------------------------------------------

std::optional<std::size_t> SummaryTable::find(const std::string& name) const
{
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) return std::nullopt;
    return static_cast<std::size_t>(it - header.begin());
}

std::size_t SummaryTable::column(const std::string& name, const std::string& why) const
{
    if (const auto k = find(name)) return *k;
    throw summary_error(path, 1, name,
                        "no such column in the header (" + why +
                            "; a summary written by `cratersim sweep` has it: rewrite it with that sweep)");
}

const std::string& SummaryTable::text(const Row& row, std::size_t column) const
{
    static const std::string kEmpty;
    return column < row.fields.size() ? row.fields[column] : kEmpty;
}

double SummaryTable::number(const Row& row, std::size_t column) const
{
    const std::string& s = text(row, column);
    if (s.empty() || s == "nan" || s == "NaN") return std::nan("");
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
        throw summary_error(path, row.line, header[column],
                            "'" + s + "': not a finite number (allowed: a number or empty)");
    return v;
}

SummaryTable read_summary_csv(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError("cannot read " + path);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw IoError("cannot read " + path);

    SummaryTable t;
    t.path = path;
    std::vector<std::vector<std::string>> records;
    std::vector<int> lines;
    std::vector<std::string> record;
    std::string field;
    int line = 1, record_line = 1;
    bool quoted = false, field_started = false;
    const auto end_record = [&] {
        record.push_back(field);
        field.clear();
        // A blank line is no record.
        if (!(record.size() == 1 && record[0].empty() && !field_started)) {
            records.push_back(std::move(record));
            lines.push_back(record_line);
        }
        record.clear();
        field_started = false;
    };
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (quoted) {
            if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
                field += '"';
                ++i;
            } else if (c == '"') {
                quoted = false;
            } else {
                if (c == '\n') ++line;
                field += c;
            }
            continue;
        }
        if (c == '"') {
            quoted = true;
            field_started = true;
        } else if (c == ',') {
            record.push_back(field);
            field.clear();
            field_started = true;
        } else if (c == '\n' || c == '\r') {
            if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
            end_record();
            ++line;
            record_line = line;
        } else {
            field += c;
            field_started = true;
        }
    }
    if (quoted) throw summary_error(path, record_line, "", "a quoted field is not closed (a '\"' is missing)");
    if (!field.empty() || !record.empty() || field_started) end_record();
    if (records.empty()) throw summary_error(path, 1, "", "empty file: no header (expected case,status,...)");

    t.header = records[0];
    for (std::size_t k = 0; k < t.header.size(); ++k) {
        if (t.header[k].empty())
            throw summary_error(path, 1, "", "column " + std::to_string(k + 1) + " of the header has no name");
        if (std::find(t.header.begin(), t.header.begin() + static_cast<std::ptrdiff_t>(k), t.header[k]) !=
            t.header.begin() + static_cast<std::ptrdiff_t>(k))
            throw summary_error(path, 1, t.header[k], "column named twice in the header");
    }
    for (std::size_t r = 1; r < records.size(); ++r) {
        if (records[r].size() > t.header.size())
            throw summary_error(path, lines[r], "",
                                std::to_string(records[r].size()) + " fields, more than the header's " +
                                    std::to_string(t.header.size()));
        records[r].resize(t.header.size());
        t.rows.push_back({lines[r], std::move(records[r])});
    }
    return t;
}

const std::vector<std::string>& fate_names()
{
    static const std::vector<std::string> kNames{"partial_burying", "penetration",       "subsurface_glide",
                                                 "subsurface_rise", "retained_ricochet", "ricochet"};
    return kNames;
}

const std::vector<std::string>& crater_class_names()
{
    static const std::vector<std::string> kNames{"circle", "ellipse", "tadpole", "goutte", "transitional"};
    return kNames;
}

const std::vector<std::string>& spin_axis_names()
{
    static const std::vector<std::string> kNames{"vertical", "transverse", "impact_direction", "vector"};
    return kNames;
}

namespace {

/// The done rows of a summary and their values, by column name, for one chart.
class Cases {
public:
    Cases(const SummaryTable& t, std::string chart) : t_(t), chart_(std::move(chart))
    {
        status_ = t.column("status", "every chart plots the rows with status done");
        for (const SummaryTable::Row& r : t.rows)
            if (t.text(r, status_) == "done") done_.push_back(&r);
    }

    /// A column the chart needs.
    std::size_t need(const std::string& name) const { return t_.column(name, "chart " + chart_ + " needs it"); }
    const std::vector<const SummaryTable::Row*>& done() const { return done_; }
    double number(const SummaryTable::Row& r, std::size_t c) const { return t_.number(r, c); }
    /// A name from `allowed` (index), or -1 for an empty field. \throws InputError for another.
    int category(const SummaryTable::Row& r, std::size_t c, const std::vector<std::string>& allowed) const
    {
        const std::string& s = t_.text(r, c);
        if (s.empty()) return -1;
        const auto it = std::find(allowed.begin(), allowed.end(), s);
        if (it == allowed.end())
            throw summary_error(t_.path, r.line, t_.header[c],
                                "'" + s + "': not allowed (allowed " + joined(allowed) + ")");
        return static_cast<int>(it - allowed.begin());
    }
    const SummaryTable& table() const { return t_; }

private:
    const SummaryTable& t_;
    std::string chart_;
    std::size_t status_ = 0;
    std::vector<const SummaryTable::Row*> done_;
};

// Encodings shared by the charts: a colour per fate, a marker per crater class.
constexpr Marker kClassMarkers[] = {Marker::Circle, Marker::Diamond, Marker::TriangleUp, Marker::TriangleDown,
                                    Marker::Square};
constexpr Marker kSeriesMarkers[] = {Marker::Circle,       Marker::Square, Marker::TriangleUp, Marker::Diamond,
                                     Marker::TriangleDown, Marker::Star,   Marker::OpenCircle, Marker::OpenSquare};
constexpr int kSeriesMarkerCount = static_cast<int>(std::size(kSeriesMarkers));

std::string spaced(std::string s)
{
    std::replace(s.begin(), s.end(), '_', ' ');
    return s;
}

std::string sig(double v) { return format_sig(v, 3); }

std::string spin_axis_label(const std::string& axis)
{
    if (axis == "vertical") return "vertical (ω_{y})";
    if (axis == "transverse") return "transverse (ω_{z})";
    if (axis == "impact_direction") return "impact direction (ω_{xy})";
    return "vector (ω given)";
}

/// Sorted distinct values.
std::vector<double> distinct(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return v;
}

/// The note for done cases that lack a value the chart needs.
void note_left_out(SweepChart& out, std::size_t left_out, const std::string& what)
{
    if (left_out > 0)
        out.notes.push_back(std::to_string(left_out) + " done case" + (left_out == 1 ? "" : "s") + " without " + what +
                            " left out");
}

/// The footer (N, notes) and the nothing-to-draw verdict, once the panels are built.
void finish(SweepChart& out, const Cases& cases, const std::string& needs)
{
    out.done = cases.done().size();
    out.rows = cases.table().rows.size();
    if (out.cases == 0) {
        out.drawable = false;
        out.needs = needs;
        out.notes.insert(out.notes.begin(), "too few cases: none to draw (" + std::to_string(out.done) + " done of " +
                                                std::to_string(out.rows) + " rows); the chart needs " + needs);
    }
    const std::string file = std::filesystem::path(cases.table().path).filename().string();
    out.figure.footer.push_back("N = " + std::to_string(out.cases) + " case" + (out.cases == 1 ? "" : "s") +
                                " plotted (" + std::to_string(out.done) + " done of " + std::to_string(out.rows) +
                                " in " + file + ")");
    for (const std::string& n : out.notes) out.figure.footer.push_back(n);
}

/// A page wide enough for its panels: 3 in a row, at most 4 columns.
void size_for_panels(Figure& f)
{
    const int n = static_cast<int>(f.panels.size());
    f.columns = n <= 3 ? n : n <= 4 ? 2 : n <= 9 ? 3 : 4;
    const int rows = (n + f.columns - 1) / f.columns;
    f.width_px = f.columns >= 3 ? 1500 : 1280;
    f.height_px = rows == 1 ? 680 : std::min(1400, 120 + 430 * rows);
}

// ---- Shape and fate maps --------------------------------------------------------------------

struct MapPoint {
    double x = 0, y = 0, group = 0;
    int fate = 0, shape = 0;
};

/// Spreads points that coincide in a panel apart (along x, or along y on a category axis) so that
/// each can be seen; returns how many were moved.
std::size_t spread_coincident(std::vector<MapPoint>& pts, bool log_x, bool y_categories)
{
    std::map<std::pair<double, double>, std::vector<std::size_t>> at;
    for (std::size_t i = 0; i < pts.size(); ++i) at[{pts[i].x, pts[i].y}].push_back(i);
    double lo = 0, hi = 0;
    bool first = true;
    for (const MapPoint& p : pts) {
        const double v = log_x ? std::log10(p.x) : p.x;
        lo = first ? v : std::min(lo, v);
        hi = first ? v : std::max(hi, v);
        first = false;
    }
    const double step_x = hi > lo ? 0.015 * (hi - lo) : log_x ? 0.02 : std::max(0.02 * std::abs(lo), 0.02);
    std::size_t moved = 0;
    for (auto& [key, idx] : at) {
        if (idx.size() < 2) continue;
        const double m = static_cast<double>(idx.size());
        for (std::size_t k = 0; k < idx.size(); ++k) {
            const double off = static_cast<double>(k) - (m - 1.0) / 2.0;
            MapPoint& p = pts[idx[k]];
            if (y_categories) p.y += off * std::min(0.12, 0.8 / m);
            else if (log_x) p.x *= std::pow(10.0, off * step_x);
            else p.x += off * step_x;
        }
        moved += idx.size();
    }
    return moved;
}

/// Points by (class, fate): a marker per class, a colour per fate.
std::vector<FigureSeries> map_series(const std::vector<MapPoint>& pts)
{
    std::map<std::pair<int, int>, FigureSeries> by;
    for (const MapPoint& p : pts) {
        FigureSeries& s = by[{p.shape, p.fate}];
        s.marker = kClassMarkers[p.shape];
        s.color = p.fate;
        s.x.push_back(p.x);
        s.y.push_back(p.y);
    }
    std::vector<FigureSeries> out;
    for (auto& [k, s] : by) out.push_back(std::move(s));
    return out;
}

std::vector<LegendEntry> fate_class_legend(const std::set<int>& fates, const std::set<int>& classes)
{
    std::vector<LegendEntry> l;
    l.push_back({"colour: fate", Marker::None, false, false, -2});
    for (int f : fates) l.push_back({spaced(fate_names()[f]), Marker::Circle, false, false, f});
    l.push_back({"marker: class", Marker::None, false, false, -2});
    for (int c : classes) l.push_back({spaced(crater_class_names()[c]), kClassMarkers[c], false, false, -2});
    return l;
}

struct MapSpec {
    std::string x_column, x_label;
    bool log_x = false;
    std::string y_column, y_label;  ///< "spin_axis": the spin axes as categories
    std::string panel_column;  ///< empty: one panel
    std::function<std::string(double)> panel_title;
    std::string title;
};

SweepChart shape_map(const SummaryTable& t, const std::string& name, const MapSpec& spec)
{
    SweepChart out;
    out.name = name;
    const Cases cases(t, name);
    const bool y_axis = spec.y_column == "spin_axis";
    const std::size_t cx = cases.need(spec.x_column), cy = cases.need(spec.y_column), cf = cases.need("fate"),
                      cc = cases.need("crater_class");
    const std::optional<std::size_t> cp =
        spec.panel_column.empty() ? std::nullopt : std::optional<std::size_t>(cases.need(spec.panel_column));
    std::vector<MapPoint> pts;
    std::size_t left_out = 0, not_positive = 0;
    for (const SummaryTable::Row* r : cases.done()) {
        MapPoint p;
        p.x = cases.number(*r, cx);
        p.y = y_axis ? cases.category(*r, cy, spin_axis_names()) : cases.number(*r, cy);
        p.group = cp ? cases.number(*r, *cp) : 0.0;
        p.fate = cases.category(*r, cf, fate_names());
        p.shape = cases.category(*r, cc, crater_class_names());
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.group) || p.fate < 0 || p.shape < 0 ||
            (y_axis && p.y < 0)) {
            ++left_out;
            continue;
        }
        if (spec.log_x && p.x <= 0) {
            ++not_positive;
            continue;
        }
        pts.push_back(p);
    }
    note_left_out(
        out, left_out,
        spec.x_column + ", " + spec.y_column + (cp ? ", " + spec.panel_column : "") + ", fate or crater_class");
    if (not_positive > 0)
        out.notes.push_back(std::to_string(not_positive) + " case(s) with " + spec.x_column +
                            " <= 0 left out (log axis)");
    out.cases = pts.size();

    std::vector<std::string> categories;
    if (y_axis) {
        // The three axes of the paper always; "vector" where a case has it.
        std::vector<int> map(spin_axis_names().size(), -1);
        for (int k = 0; k < 3; ++k) map[k] = k;
        if (std::any_of(pts.begin(), pts.end(), [](const MapPoint& p) { return p.y == 3; })) map[3] = 3;
        for (int k = 0; k < 4; ++k)
            if (map[k] >= 0) categories.push_back(spin_axis_label(spin_axis_names()[k]));
    }
    std::vector<double> groups;
    for (const MapPoint& p : pts) groups.push_back(p.group);
    groups = distinct(groups);
    if (groups.empty()) groups.push_back(0.0);
    std::size_t spread = 0;
    std::set<int> fates, classes;
    for (double g : groups) {
        FigurePanel panel;
        panel.title = cp && spec.panel_title ? spec.panel_title(g) : "";
        panel.x_label = spec.x_label;
        panel.y_label = spec.y_label;
        panel.log_x = spec.log_x;
        panel.y_categories = categories;
        std::vector<MapPoint> in;
        for (const MapPoint& p : pts)
            if (p.group == g) in.push_back(p);
        spread += spread_coincident(in, spec.log_x, y_axis);
        for (const MapPoint& p : in) {
            fates.insert(p.fate);
            classes.insert(p.shape);
        }
        panel.series = map_series(in);
        out.figure.panels.push_back(std::move(panel));
    }
    if (spread > 0)
        out.notes.push_back(std::to_string(spread) + " coincident points spread " +
                            (y_axis ? "up and down" : "sideways") + " to be seen");
    out.figure.title = spec.title;
    out.figure.legend = fate_class_legend(fates, classes);
    size_for_panels(out.figure);
    finish(out, cases,
           "done cases with " + spec.x_column + ", " + spec.y_column + (cp ? ", " + spec.panel_column : "") +
               ", fate and crater_class");
    return out;
}

const char* const kFroudeLabel = "Fr = V_{p}²/(g D_{p})";
const char* const kNuLabel = "ν = ω D_{p}/V_{p}";

SweepChart chart_alpha_fr(const SummaryTable& t)
{
    return shape_map(t, "alpha-fr",
                     {"froude", kFroudeLabel, true, "alpha_deg", "α (°)", "packing_fraction",
                      [](double v) { return "φ = " + sig(v); }, "Crater shape and projectile fate: α against Fr"});
}

SweepChart chart_phi_fr(const SummaryTable& t)
{
    return shape_map(
        t, "phi-fr",
        {"froude", kFroudeLabel, true, "packing_fraction", "φ (packing fraction)", "alpha_deg",
         [](double v) { return "α = " + sig(v) + "°"; }, "Crater shape and projectile fate: φ against Fr"});
}

SweepChart chart_alpha_nu(const SummaryTable& t)
{
    // Panels by impact speed, titled with its Froude number where the summary has one per speed.
    std::map<double, std::set<double>> fr_of;
    if (const auto cs = t.find("speed_m_s"), cf = t.find("froude"); cs && cf)
        for (const SummaryTable::Row& r : t.rows) {
            const std::string &s = t.text(r, *cs), &f = t.text(r, *cf);
            char* e1 = nullptr;
            char* e2 = nullptr;
            const double vs = std::strtod(s.c_str(), &e1), vf = std::strtod(f.c_str(), &e2);
            if (!s.empty() && !f.empty() && *e1 == '\0' && *e2 == '\0') fr_of[vs].insert(vf);
        }
    return shape_map(t, "alpha-nu",
                     {"spin_nu", kNuLabel, false, "alpha_deg", "α (°)", "speed_m_s",
                      [fr_of](double v) {
                          std::string s = "V_{p} = " + sig(v) + " m/s";
                          const auto it = fr_of.find(v);
                          if (it != fr_of.end() && it->second.size() == 1)
                              s += " (Fr = " + sig(*it->second.begin()) + ")";
                          return s;
                      },
                      "Crater shape and projectile fate: α against spin ν"});
}

SweepChart chart_spin_nu(const SummaryTable& t)
{
    return shape_map(t, "spin-nu",
                     {"spin_nu", kNuLabel, false, "spin_axis", "spin axis", "", nullptr,
                      "Crater shape and projectile fate: spin axis against ν"});
}

// ---- Aspect against Fr ----------------------------------------------------------------------

SweepChart chart_aspect_fr(const SummaryTable& t)
{
    SweepChart out;
    out.name = "aspect-fr";
    const Cases cases(t, out.name);
    const std::size_t cfr = cases.need("froude"), ca = cases.need("alpha_deg"), cphi = cases.need("packing_fraction"),
                      cf = cases.need("fate");
    // L_x / L_z from the extents; aspect_ratio (the same ratio, morphology/crater.h) where they are not.
    const bool extents = t.find("l_x_m") && t.find("l_z_m");
    const std::size_t clx = extents ? *t.find("l_x_m") : cases.need("aspect_ratio"),
                      clz = extents ? *t.find("l_z_m") : clx;
    struct P {
        double fr, alpha, phi, aspect;
        int fate;
    };
    std::vector<P> pts;
    std::size_t left_out = 0;
    for (const SummaryTable::Row* r : cases.done()) {
        P p{cases.number(*r, cfr), cases.number(*r, ca), cases.number(*r, cphi), 0.0,
            cases.category(*r, cf, fate_names())};
        p.aspect = extents ? cases.number(*r, clx) / cases.number(*r, clz) : cases.number(*r, clx);
        if (!std::isfinite(p.fr) || p.fr <= 0 || !std::isfinite(p.alpha) || !std::isfinite(p.phi) ||
            !std::isfinite(p.aspect) || p.aspect <= 0 || p.fate < 0) {
            ++left_out;
            continue;
        }
        pts.push_back(p);
    }
    note_left_out(out, left_out, "froude > 0, alpha_deg, packing_fraction, fate or a crater's L_x/L_z");
    out.cases = pts.size();
    std::vector<double> alphas, phis;
    for (const P& p : pts) {
        alphas.push_back(p.alpha);
        phis.push_back(p.phi);
    }
    alphas = distinct(alphas);
    phis = distinct(phis);
    if (alphas.empty()) alphas.push_back(0.0);
    std::set<int> fates;
    bool any_line = false;
    for (double a : alphas) {
        FigurePanel panel;
        panel.title = "α = " + sig(a) + "°";
        panel.x_label = kFroudeLabel;
        panel.y_label = "L_{x}/L_{z}";
        panel.log_x = true;
        panel.y_references = {1.0};
        for (std::size_t k = 0; k < phis.size(); ++k) {
            // A grey guide through the mean aspect at each Fr, then the points coloured by fate.
            std::map<double, std::pair<double, int>> mean;
            std::map<int, FigureSeries> by_fate;
            for (const P& p : pts) {
                if (p.alpha != a || p.phi != phis[k]) continue;
                auto& m = mean[p.fr];
                m.first += p.aspect;
                ++m.second;
                FigureSeries& s = by_fate[p.fate];
                s.marker = kSeriesMarkers[k % kSeriesMarkerCount];
                s.color = p.fate;
                s.x.push_back(p.fr);
                s.y.push_back(p.aspect);
                fates.insert(p.fate);
            }
            if (mean.size() >= 2) {
                FigureSeries guide;
                guide.marker = Marker::None;
                guide.line = true;
                guide.color = -1;
                guide.dashed = k % 2 == 1;
                for (const auto& [fr, m] : mean) {
                    guide.x.push_back(fr);
                    guide.y.push_back(m.first / m.second);
                }
                panel.series.push_back(std::move(guide));
                any_line = true;
            }
            for (auto& [f, s] : by_fate) panel.series.push_back(std::move(s));
        }
        out.figure.panels.push_back(std::move(panel));
    }
    if (!any_line && out.cases > 0)
        out.notes.push_back("too few cases for the guide lines: no packing fraction has 2 distinct Fr at one α");
    out.figure.title = "Crater aspect L_{x}/L_{z} against Fr (series: φ; colour: fate)";
    size_for_panels(out.figure);
    out.figure.legend.push_back({"marker: φ", Marker::None, false, false, -2});
    for (std::size_t k = 0; k < phis.size(); ++k)
        out.figure.legend.push_back(
            {"φ = " + sig(phis[k]), kSeriesMarkers[k % kSeriesMarkerCount], true, k % 2 == 1, -1});
    out.figure.legend.push_back({"colour: fate", Marker::None, false, false, -2});
    for (int f : fates) out.figure.legend.push_back({spaced(fate_names()[f]), Marker::Circle, false, false, f});
    out.figure.legend.push_back({"L_{x} = L_{z}", Marker::None, true, true, -1});
    finish(out, cases, "done cases with froude > 0, alpha_deg, packing_fraction, fate and l_x_m/l_z_m");
    return out;
}

// ---- Crater diameter against drop height ----------------------------------------------------

SweepChart chart_deq_h(const SummaryTable& t)
{
    SweepChart out;
    out.name = "deq-h";
    const Cases cases(t, out.name);
    const std::size_t ch = cases.need("total_drop_m"), carea = cases.need("d_area_m"), ceq = cases.need("d_eq_m"),
                      ck = cases.need("uehara_prefactor");
    FigureSeries area{"D_{area} = (4A/π)^{1/2}", {}, {}, Marker::Circle, false, false, 0, 1.0};
    FigureSeries eq{"D_{eq} = 4A/P", {}, {}, Marker::OpenSquare, false, false, 1, 1.0};
    std::vector<double> hs, ks;
    std::size_t left_out = 0;
    for (const SummaryTable::Row* r : cases.done()) {
        const double h = cases.number(*r, ch), da = cases.number(*r, carea), de = cases.number(*r, ceq),
                     k = cases.number(*r, ck);
        const bool a_ok = std::isfinite(da) && da > 0, e_ok = std::isfinite(de) && de > 0;
        if (!std::isfinite(h) || h <= 0 || (!a_ok && !e_ok)) {
            ++left_out;
            continue;
        }
        if (a_ok) {
            area.x.push_back(h);
            area.y.push_back(1e3 * da);
        }
        if (e_ok) {
            eq.x.push_back(h);
            eq.y.push_back(1e3 * de);
        }
        hs.push_back(h);
        if (std::isfinite(k) && k > 0) ks.push_back(k);
    }
    note_left_out(out, left_out, "total_drop_m > 0 and a crater diameter (d_area_m, d_eq_m)");
    out.cases = hs.size();
    hs = distinct(hs);
    ks = distinct(ks);
    FigurePanel panel;
    panel.x_label = "H = h + δ_{y} (m)";
    panel.y_label = "crater diameter (mm)";
    panel.log_x = panel.log_y = true;
    if (!hs.empty()) {
        double lo = hs.front(), hi = hs.back();
        if (hs.size() < 2) {
            out.notes.push_back("too few cases: one H value; the Uehara law is drawn over ±30 % of it");
            lo /= 1.3;
            hi *= 1.3;
        }
        for (std::size_t j = 0; j < ks.size() && j < 6; ++j) {
            FigureSeries law;
            law.label = "Uehara et al., k = " + sig(ks[j]) + " m^{3/4}";
            law.marker = Marker::None;
            law.line = true;
            law.dashed = j % 2 == 1;
            law.color = j == 0 ? 9 : 2 + static_cast<int>(j);
            for (int i = 0; i <= 40; ++i) {
                const double h = lo * std::pow(hi / lo, i / 40.0);
                law.x.push_back(h);
                law.y.push_back(1e3 * ks[j] * std::pow(h, 0.25));
            }
            panel.series.push_back(std::move(law));
        }
        if (ks.size() > 6)
            out.notes.push_back("only the first 6 of " + std::to_string(ks.size()) + " Uehara prefactors drawn");
        if (ks.empty()) out.notes.push_back("no uehara_prefactor: the Uehara law is not drawn");
    }
    panel.series.push_back(std::move(area));
    panel.series.push_back(std::move(eq));
    out.figure.panels.push_back(std::move(panel));
    out.figure.title = "Crater diameter against total drop H (Uehara et al., paper eq. 4: D_{c} = k H^{1/4}, H in m)";
    finish(out, cases, "done cases with total_drop_m > 0 and d_area_m or d_eq_m");
    return out;  // the legend: the labelled series (the law first, then the points)
}

// ---- Displacements against nu ---------------------------------------------------------------

SweepChart chart_deltas_nu(const SummaryTable& t)
{
    SweepChart out;
    out.name = "deltas-nu";
    const Cases cases(t, out.name);
    const std::size_t cn = cases.need("spin_nu"), cs = cases.need("spin_axis");
    const std::size_t cd[3] = {cases.need("delta_x_over_dp"), cases.need("delta_y_over_dp"),
                               cases.need("delta_z_over_dp")};
    const char* const titles[3] = {"δ_{x}/D_{p}: along the impact", "δ_{y}/D_{p}: vertical",
                                   "δ_{z}/D_{p}: transverse (Magnus effect)"};
    const char* const labels[3] = {"δ_{x}/D_{p}", "δ_{y}/D_{p}", "δ_{z}/D_{p}"};
    std::vector<FigurePanel> panels(3);
    for (int d = 0; d < 3; ++d) {
        panels[d].title = titles[d];
        panels[d].x_label = kNuLabel;
        panels[d].y_label = labels[d];
        panels[d].y_references = {0.0};
        for (std::size_t a = 0; a < spin_axis_names().size(); ++a) {
            FigureSeries s;
            s.label = spin_axis_label(spin_axis_names()[a]);
            s.marker = kSeriesMarkers[a];
            s.color = static_cast<int>(a);
            panels[d].series.push_back(std::move(s));
        }
    }
    std::size_t left_out = 0;
    for (const SummaryTable::Row* r : cases.done()) {
        const double nu = cases.number(*r, cn);
        const int axis = cases.category(*r, cs, spin_axis_names());
        double v[3];
        for (int d = 0; d < 3; ++d) v[d] = cases.number(*r, cd[d]);
        if (!std::isfinite(nu) || axis < 0 || !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) {
            ++left_out;
            continue;
        }
        for (int d = 0; d < 3; ++d) {
            panels[d].series[axis].x.push_back(nu);
            panels[d].series[axis].y.push_back(v[d]);
        }
        ++out.cases;
    }
    note_left_out(out, left_out, "spin_nu, spin_axis or the displacements delta_x/y/z_over_dp");
    for (FigurePanel& p : panels) {
        std::vector<FigureSeries> kept;
        for (FigureSeries& s : p.series)
            if (!s.x.empty()) kept.push_back(std::move(s));
        p.series = std::move(kept);
    }
    out.figure.panels = std::move(panels);
    out.figure.title = "Projectile displacement from first contact to rest against spin ν, by spin axis";
    size_for_panels(out.figure);
    finish(out, cases, "done cases with spin_nu, spin_axis and delta_x/y/z_over_dp");
    return out;
}

// ---- The shape x fate matrix ----------------------------------------------------------------

SweepChart chart_shape_fate(const SummaryTable& t)
{
    SweepChart out;
    out.name = "shape-fate";
    const Cases cases(t, out.name);
    const ShapeFateMatrix m = count_shape_fate(t);
    out.cases = m.total;
    note_left_out(out, cases.done().size() - m.total, "fate or crater_class");
    FigurePanel panel;
    std::size_t most = 0;
    for (const auto& row : m.counts)
        for (std::size_t c : row) most = std::max(most, c);
    for (std::size_t f = 0; f < m.fates.size(); ++f) {
        std::size_t sum = 0;
        for (std::size_t c = 0; c < m.classes.size(); ++c) sum += m.counts[c][f];
        std::string label = m.fates[f];  // on two lines: the cells are narrow
        const std::size_t cut = label.find('_');
        label = cut == std::string::npos ? label + "\n("
                                         : label.substr(0, cut) + "\n" + spaced(label.substr(cut + 1)) + " (";
        panel.x_categories.push_back(label + std::to_string(sum) + ")");
    }
    // Circle on top, as the paper lists them.
    for (std::size_t c = m.classes.size(); c-- > 0;) {
        std::size_t sum = 0;
        for (std::size_t f = 0; f < m.fates.size(); ++f) sum += m.counts[c][f];
        panel.y_categories.push_back(m.classes[c] + " (" + std::to_string(sum) + ")");
    }
    for (std::size_t c = 0; c < m.classes.size(); ++c)
        for (std::size_t f = 0; f < m.fates.size(); ++f) {
            const std::size_t n = m.counts[c][f];
            render::FigureCell cell;
            cell.col = static_cast<int>(f);
            cell.row = static_cast<int>(m.classes.size() - 1 - c);
            cell.weight = most > 0 ? static_cast<double>(n) / static_cast<double>(most) : 0.0;
            cell.text = n == 0 ? "0" : std::to_string(n) + " (" + format_sig(m.percent(c, f), 3) + " %)";
            panel.cells.push_back(std::move(cell));
        }
    panel.x_label = "projectile fate (cases)";
    panel.y_label = "crater class (cases)";
    out.figure.panels.push_back(std::move(panel));
    out.figure.title = "Crater shape against projectile fate: cases and per cent of N";
    out.figure.legend = {{"cell: cases (% of N)", Marker::None, false, false, -2},
                         {"shade: cases / most", Marker::None, false, false, -2},
                         {"(column, row totals", Marker::None, false, false, -2},
                         {" in brackets)", Marker::None, false, false, -2}};
    out.figure.height_px = 760;
    finish(out, cases, "done cases with fate and crater_class");
    return out;
}

// ---- Penetration scaling --------------------------------------------------------------------

SweepChart chart_penetration(const SummaryTable& t)
{
    SweepChart out;
    out.name = "penetration";
    const Cases cases(t, out.name);
    const std::size_t cd = cases.need("penetration_depth_m"), ch = cases.need("total_drop_m"),
                      cp = cases.need("projectile_diameter_m"), cphi = cases.need("packing_fraction");
    std::vector<double> dy, xs, phis;
    std::size_t left_out = 0, not_positive = 0;
    for (const SummaryTable::Row* r : cases.done()) {
        const double d = cases.number(*r, cd), h = cases.number(*r, ch), dp = cases.number(*r, cp),
                     phi = cases.number(*r, cphi);
        if (!std::isfinite(d) || !std::isfinite(h) || !std::isfinite(dp) || !std::isfinite(phi)) {
            ++left_out;
            continue;
        }
        if (d <= 0 || h <= 0 || dp <= 0 || phi <= 0) {
            ++not_positive;
            continue;
        }
        dy.push_back(d);
        xs.push_back(std::cbrt(dp * dp * h));
        phis.push_back(phi);
    }
    note_left_out(out, left_out, "penetration_depth_m, total_drop_m, projectile_diameter_m or packing_fraction");
    if (not_positive > 0)
        out.notes.push_back(std::to_string(not_positive) +
                            " case(s) with penetration_depth_m (delta_y) <= 0 (or H, D_p, phi <= 0) left out");
    out.cases = dy.size();
    const PenetrationFit fit = fit_penetration_exponent(dy, xs, phis);
    const std::string n_text = format_sig(fit.n, 3);
    if (!fit.fitted && out.cases > 0)
        out.notes.push_back("too few cases to fit n: " + std::to_string(fit.distinct_phi) +
                            " distinct packing fraction (2 needed): drawn with the earlier n = 9/2");
    out.values.emplace_back("n", fit.n);
    out.values.emplace_back("n_fitted", fit.fitted ? 1.0 : 0.0);
    out.values.emplace_back("c", std::exp(fit.log_c));
    const std::vector<double> levels = distinct(phis);
    FigurePanel panel;
    panel.x_label = "X = D_{p}^{2/3} H^{1/3} (m)";
    panel.y_label = "δ_{y} φ^{n} (m)";
    panel.log_x = panel.log_y = true;
    for (std::size_t k = 0; k < levels.size(); ++k) {
        FigureSeries s;
        s.label = "φ = " + sig(levels[k]);
        s.marker = kSeriesMarkers[k % kSeriesMarkerCount];
        s.color = static_cast<int>(k);
        for (std::size_t i = 0; i < dy.size(); ++i)
            if (phis[i] == levels[k]) {
                s.x.push_back(xs[i]);
                s.y.push_back(dy[i] * std::pow(phis[i], fit.n));
            }
        panel.series.push_back(std::move(s));
    }
    const std::vector<double> dx = distinct(xs);
    if (dx.size() >= 2) {
        FigureSeries line;
        line.label = "δ_{y} φ^{n} = " + format_sig(std::exp(fit.log_c), 3) + " X";
        line.marker = Marker::None;
        line.line = true;
        line.dashed = true;
        line.color = 9;
        for (double x : {dx.front(), dx.back()}) {
            line.x.push_back(x);
            line.y.push_back(std::exp(fit.log_c) * x);
        }
        panel.series.push_back(std::move(line));
    } else if (out.cases > 0) {
        out.notes.push_back("too few cases for the line delta_y phi^n = c X: fewer than 2 distinct X");
    }
    out.figure.panels.push_back(std::move(panel));
    out.figure.title = fit.fitted
                           ? "Penetration: δ_{y} φ^{n} against D_{p}^{2/3} H^{1/3}, n = " + n_text + " (fitted over " +
                                 std::to_string(fit.distinct_phi) + " φ; the group's earlier n = 9/2)"
                           : "Penetration: δ_{y} φ^{n} against D_{p}^{2/3} H^{1/3}, n = 9/2 (earlier value; "
                             "not fitted)";
    finish(out, cases,
           "done cases with penetration_depth_m > 0, total_drop_m > 0, projectile_diameter_m and packing_fraction "
           "(2 distinct packing fractions to fit n)");
    return out;
}

// ---- Convergence in bed size ----------------------------------------------------------------

SweepChart chart_bed_size(const SummaryTable& t)
{
    SweepChart out;
    out.name = "bed-size";
    const Cases cases(t, out.name);
    const std::size_t cb = cases.need("bed_diameter_m"), cdp = cases.need("projectile_diameter_m"),
                      cc = cases.need("crater_class"), cf = cases.need("fate");
    const std::size_t csize[3] = {cases.need("l_x_m"), cases.need("l_z_m"), cases.need("d_area_m")};
    const std::size_t cdepth[3] = {cases.need("max_depth_m"), cases.need("delta_y_over_dp"),
                                   cases.need("delta_x_over_dp")};
    // Optional: the live region of a held far bed, and how close the crater came to its band.
    const std::optional<std::size_t> clive = t.find("live_diameter_m"), cclear = t.find("live_clearance_m"),
                                     cgrain = t.find("grain_diameter_m");
    struct Point {
        double size_mm;
        double v[6];  // L_x, L_z, D_area, depth, delta_y, delta_x (mm)
        int cls, fate;
        bool band;
    };
    std::vector<Point> pts;
    std::size_t left_out = 0;
    for (const SummaryTable::Row* r : cases.done()) {
        const double live = clive ? cases.number(*r, *clive) : NAN;
        const double size = std::isfinite(live) && live > 0 ? live : cases.number(*r, cb);
        const double dp = cases.number(*r, cdp);
        Point p{
            1e3 * size, {}, cases.category(*r, cc, crater_class_names()), cases.category(*r, cf, fate_names()), false};
        bool ok = std::isfinite(size) && size > 0 && std::isfinite(dp);
        for (int k = 0; k < 3; ++k) {
            p.v[k] = 1e3 * cases.number(*r, csize[k]);
            p.v[3 + k] = 1e3 * cases.number(*r, cdepth[k]) * (k == 0 ? 1.0 : dp);
        }
        for (double v : p.v) ok = ok && std::isfinite(v);
        if (!ok) {
            ++left_out;
            continue;
        }
        if (cclear && cgrain) {
            const double clear = cases.number(*r, *cclear), d = cases.number(*r, *cgrain);
            p.band = std::isfinite(clear) && std::isfinite(d) && clear <= kWallBandDiameters * d;
        }
        pts.push_back(p);
    }
    note_left_out(out, left_out, "a bed size, L_x, L_z, D_area, max depth or the displacements");
    std::stable_sort(pts.begin(), pts.end(), [](const Point& a, const Point& b) { return a.size_mm < b.size_mm; });
    out.cases = pts.size();
    const std::string x_label = clive ? "live region diameter, else bed diameter (mm)" : "bed diameter (mm)";
    const char* const names[6] = {"L_{x}", "L_{z}", "D_{area}", "max depth", "δ_{y} (down)", "δ_{x} (downrange)"};
    std::vector<FigurePanel> panels(4);
    // Cases of one size (bed seeds) make the spread: the band around the largest size's mean is
    // max(the widest max - min at any size, 3 %) wide each side, as the speed-accuracy study's
    // tolerance; the line joins the means of the sizes.
    std::vector<std::pair<std::size_t, std::size_t>> groups;  // [first, last) of pts per size
    for (std::size_t a = 0; a < pts.size();) {
        std::size_t e = a;
        while (e < pts.size() && pts[e].size_mm == pts[a].size_mm) ++e;
        groups.emplace_back(a, e);
        a = e;
    }
    bool replicated = false;
    for (const auto& [a, e] : groups) replicated = replicated || e - a > 1;
    // (The title fits its panel: the bands are the largest size's mean, or its one value, ± that.)
    panels[0].title = replicated ? "Crater size (bands ± max(seed spread, 3 %))" : "Crater size (bands ± 3 %)";
    panels[1].title = "Depth and the projectile's travel";
    for (int g = 0; g < 2; ++g) {
        FigurePanel& panel = panels[static_cast<std::size_t>(g)];
        panel.x_label = x_label;
        panel.y_label = g == 0 ? "length (mm)" : "depth, displacement (mm)";
        FigureSeries band{"reached the band of the held bed", {}, {}, Marker::Cross, false, false, -2, 1.6};
        for (int k = 0; k < 3; ++k) {
            const int m = 3 * g + k;
            FigureSeries points{names[m], {}, {}, kSeriesMarkers[k], !replicated, false, m, 1.0};
            FigureSeries means{"", {}, {}, Marker::None, true, false, m, 1.0};
            double spread = 0.0, mean = 0.0;
            for (const auto& [a, e] : groups) {
                double lo = HUGE_VAL, hi = -HUGE_VAL, sum = 0.0;
                for (std::size_t q = a; q < e; ++q) {
                    const Point& p = pts[q];
                    points.x.push_back(p.size_mm);
                    points.y.push_back(p.v[m]);
                    if (p.band) {
                        band.x.push_back(p.size_mm);
                        band.y.push_back(p.v[m]);
                    }
                    lo = std::min(lo, p.v[m]);
                    hi = std::max(hi, p.v[m]);
                    sum += p.v[m];
                }
                mean = sum / static_cast<double>(e - a);
                spread = std::max(spread, hi - lo);
                means.x.push_back(pts[a].size_mm);
                means.y.push_back(mean);
            }
            if (!pts.empty()) {
                const double tol = std::max(spread, kRelativeTolerance * std::abs(mean));  // mean: the largest size's
                panel.y_bands.emplace_back(mean - tol, mean + tol);
            }
            panel.series.push_back(std::move(points));
            if (replicated) panel.series.push_back(std::move(means));
        }
        if (!band.x.empty()) panel.series.push_back(std::move(band));
    }
    const auto category_panel = [&](FigurePanel& panel, const std::vector<std::string>& names_of, bool cls) {
        panel.x_label = x_label;
        panel.y_categories = names_of;
        for (std::string& c : panel.y_categories) c = spaced(c);
        FigureSeries s{"", {}, {}, Marker::Circle, true, false, cls ? 6 : 7, 1.2};
        for (const Point& p : pts) {
            const int v = cls ? p.cls : p.fate;
            if (v < 0) continue;
            s.x.push_back(p.size_mm);
            s.y.push_back(v);
        }
        panel.series.push_back(std::move(s));
    };
    panels[2].title = "Crater class";
    category_panel(panels[2], crater_class_names(), true);
    panels[3].title = "Projectile fate";
    category_panel(panels[3], fate_names(), false);
    std::size_t at_band = 0;
    for (const Point& p : pts) at_band += p.band ? 1 : 0;
    if (at_band > 0)
        out.notes.push_back(std::to_string(at_band) + " case" + (at_band == 1 ? "" : "s") +
                            " reached the band of the held bed (live_clearance_m within " + sig(kWallBandDiameters) +
                            " grain diameters): marked x");
    if (groups.size() < 3) out.notes.push_back("too few cases: fewer than three bed sizes for a convergence series");
    out.figure.panels = std::move(panels);
    out.figure.title = "Convergence in bed size: crater and projectile against the bed (or live region) diameter";
    size_for_panels(out.figure);
    finish(out, cases, "done cases with bed_diameter_m, L_x, L_z, D_area, max depth and the displacements");
    return out;
}

struct ChartEntry {
    const char* name;
    SweepChart (*build)(const SummaryTable&);
};
constexpr ChartEntry kCharts[] = {{"alpha-fr", chart_alpha_fr},       {"phi-fr", chart_phi_fr},
                                  {"alpha-nu", chart_alpha_nu},       {"spin-nu", chart_spin_nu},
                                  {"aspect-fr", chart_aspect_fr},     {"deq-h", chart_deq_h},
                                  {"deltas-nu", chart_deltas_nu},     {"shape-fate", chart_shape_fate},
                                  {"penetration", chart_penetration}, {"bed-size", chart_bed_size}};

}  // namespace

double ShapeFateMatrix::percent(std::size_t c, std::size_t f) const
{
    return total == 0 ? 0.0 : 100.0 * static_cast<double>(counts[c][f]) / static_cast<double>(total);
}

ShapeFateMatrix count_shape_fate(const SummaryTable& summary)
{
    const Cases cases(summary, "shape-fate");
    const std::size_t cf = cases.need("fate"), cc = cases.need("crater_class");
    ShapeFateMatrix m;
    m.classes = crater_class_names();
    m.fates = fate_names();
    m.counts.assign(m.classes.size(), std::vector<std::size_t>(m.fates.size(), 0));
    for (const SummaryTable::Row* r : cases.done()) {
        const int f = cases.category(*r, cf, fate_names()), c = cases.category(*r, cc, crater_class_names());
        if (f < 0 || c < 0) continue;
        ++m.counts[static_cast<std::size_t>(c)][static_cast<std::size_t>(f)];
        ++m.total;
    }
    return m;
}

PenetrationFit fit_penetration_exponent(const std::vector<double>& delta_y_m, const std::vector<double>& x_m,
                                        const std::vector<double>& phi)
{
    PenetrationFit fit;
    std::vector<double> u, v;  // ln phi, ln(delta_y / X)
    for (std::size_t i = 0; i < delta_y_m.size() && i < x_m.size() && i < phi.size(); ++i) {
        if (!(delta_y_m[i] > 0) || !(x_m[i] > 0) || !(phi[i] > 0) || !std::isfinite(delta_y_m[i]) ||
            !std::isfinite(x_m[i]) || !std::isfinite(phi[i]))
            continue;
        u.push_back(std::log(phi[i]));
        v.push_back(std::log(delta_y_m[i] / x_m[i]));
    }
    fit.points = u.size();
    fit.distinct_phi = distinct(u).size();
    if (u.empty()) return fit;
    const double m = static_cast<double>(u.size());
    double mu = 0, mv = 0;
    for (std::size_t i = 0; i < u.size(); ++i) {
        mu += u[i] / m;
        mv += v[i] / m;
    }
    if (fit.distinct_phi >= 2) {
        double suu = 0, suv = 0;
        for (std::size_t i = 0; i < u.size(); ++i) {
            suu += (u[i] - mu) * (u[i] - mu);
            suv += (u[i] - mu) * (v[i] - mv);
        }
        const double slope = suv / suu;
        fit.n = -slope;
        fit.log_c = mv - slope * mu;
        fit.fitted = true;
    } else {
        fit.log_c = mv + fit.n * mu;
    }
    return fit;
}

const std::vector<std::string>& sweep_chart_names()
{
    static const std::vector<std::string> kNames = [] {
        std::vector<std::string> n;
        for (const ChartEntry& e : kCharts) n.emplace_back(e.name);
        return n;
    }();
    return kNames;
}

SweepChart build_sweep_chart(const SummaryTable& summary, const std::string& name)
{
    for (const ChartEntry& e : kCharts)
        if (name == e.name) return e.build(summary);
    throw InputError(std::vector<Diagnostic>{
        Diagnostic{"", 0, "--chart", "'" + name + "': no such chart (allowed " + joined(sweep_chart_names()) + ")"}});
}

}  // namespace cratersim::pipeline
