// SPDX-License-Identifier: MIT
// The inverse match (see compare.h).
#include "pipeline/compare.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numeric>

#include "core/errors.h"
#include "core/format.h"
#include "io/run_file.h"
#include "pipeline/run_analysis.h"
#include "render/chart.h"

namespace cratersim::pipeline {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double log_of(double v) { return v > 0 && std::isfinite(v) ? std::log(v) : kNaN; }
double ratio(double a, double b) { return b > 0 && std::isfinite(a) && std::isfinite(b) ? a / b : kNaN; }

/// The descriptors from the metrics they are made of.
std::array<double, kCompareDescriptors> descriptors(double ellipticity, double feret_m, double d_area_m, double depth_m,
                                                    double rim_m, double volume_m3, double hu_1)
{
    return {log_of(ellipticity),
            log_of(ratio(feret_m, d_area_m)),
            ratio(depth_m, d_area_m),
            ratio(rim_m, d_area_m),
            log_of(ratio(volume_m3, d_area_m * d_area_m * d_area_m)),
            log_of(hu_1)};
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n == 0 ? 0.0 : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

const std::array<const char*, kCompareDescriptors>& compare_descriptor_names()
{
    static const std::array<const char*, kCompareDescriptors> names = {
        "log_ellipticity", "log_feret_over_d_area",   "depth_over_d_area",
        "rim_over_d_area", "log_volume_over_d_area3", "log_hu_1"};
    return names;
}

std::array<double, kCompareDescriptors> crater_descriptors(const morphology::CraterMetrics& m)
{
    // An outline alone (no map) has no relief: its relief descriptors are unknown, not zero.
    const bool relief = m.max_depth_m > 0;
    return descriptors(m.ellipticity, m.feret_max_m, m.d_area_m, relief ? m.max_depth_m : kNaN,
                       relief ? m.rim_height_m : kNaN, relief ? m.volume_m3 : kNaN, m.hu_moments[0]);
}

CompareResult compare_with_summary(const std::array<double, kCompareDescriptors>& query, const SummaryTable& summary,
                                   int top)
{
    const std::string why = "compare needs it";
    const std::size_t c_case = summary.column("case", why), c_status = summary.column("status", why);
    const std::size_t c_ell = summary.column("ellipticity", why), c_feret = summary.column("feret_max_m", why),
                      c_area = summary.column("d_area_m", why), c_depth = summary.column("max_depth_m", why),
                      c_rim = summary.column("rim_height_m", why), c_vol = summary.column("volume_m3", why),
                      c_hu = summary.column("hu_1", why);
    const std::optional<std::size_t> c_class = summary.find("crater_class"), c_fate = summary.find("fate");
    std::array<std::optional<std::size_t>, 4> c_cond;
    for (std::size_t k = 0; k < 4; ++k) c_cond[k] = summary.find(kCompareConditions[k]);

    struct Candidate {
        const SummaryTable::Row* row;
        std::array<double, kCompareDescriptors> d;
    };
    std::vector<Candidate> cands;
    for (const SummaryTable::Row& r : summary.rows) {
        if (summary.text(r, c_status) != "done") continue;
        const auto d = descriptors(summary.number(r, c_ell), summary.number(r, c_feret), summary.number(r, c_area),
                                   summary.number(r, c_depth), summary.number(r, c_rim), summary.number(r, c_vol),
                                   summary.number(r, c_hu));
        if (std::all_of(d.begin(), d.end(), [](double v) { return std::isfinite(v); })) cands.push_back({&r, d});
    }
    if (cands.empty())
        throw InputError(summary.path +
                         ": no done case with a crater and every descriptor (ellipticity, feret_max_m, d_area_m, "
                         "max_depth_m, rim_height_m, volume_m3, hu_1): nothing to compare with");

    CompareResult out;
    out.query = query;
    out.candidates = cands.size();
    for (int k = 0; k < kCompareDescriptors; ++k) {
        std::vector<double> v;
        for (const Candidate& c : cands) v.push_back(c.d[static_cast<std::size_t>(k)]);
        const double mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
        double var = 0.0;
        for (double x : v) var += (x - mean) * (x - mean);
        const double sd = v.size() > 1 ? std::sqrt(var / static_cast<double>(v.size() - 1)) : 0.0;
        out.scale[static_cast<std::size_t>(k)] = std::max({sd, 0.05 * std::abs(median(v)), 1e-6});
    }
    std::vector<CompareMatch> all;
    const fs::path runs = fs::path(summary.path).parent_path() / "runs";
    for (const Candidate& c : cands) {
        CompareMatch m;
        m.case_name = summary.text(*c.row, c_case);
        m.line = c.row->line;
        double sum = 0.0;
        int used = 0;
        for (std::size_t k = 0; k < static_cast<std::size_t>(kCompareDescriptors); ++k) {
            if (!std::isfinite(query[k])) continue;  // the query's missing descriptors are left out
            sum += std::pow((query[k] - c.d[k]) / out.scale[k], 2);
            ++used;
        }
        m.distance = used ? std::sqrt(sum / used) : kNaN;
        if (c_class) m.crater_class = summary.text(*c.row, *c_class);
        if (c_fate) m.fate = summary.text(*c.row, *c_fate);
        for (std::size_t k = 0; k < 4; ++k) m.conditions[k] = c_cond[k] ? summary.number(*c.row, *c_cond[k]) : kNaN;
        m.run_path = (runs / (m.case_name + ".h5")).string();
        all.push_back(std::move(m));
    }
    std::stable_sort(all.begin(), all.end(),
                     [](const CompareMatch& a, const CompareMatch& b) { return a.distance < b.distance; });
    all.resize(std::min<std::size_t>(all.size(), static_cast<std::size_t>(std::max(1, top))));
    out.matches = std::move(all);
    for (std::size_t k = 0; k < 4; ++k) {
        double lo = kNaN, hi = kNaN;
        for (const CompareMatch& m : out.matches) {
            const double v = m.conditions[k];
            if (!std::isfinite(v)) continue;
            lo = std::isfinite(lo) ? std::min(lo, v) : v;
            hi = std::isfinite(hi) ? std::max(hi, v) : v;
        }
        out.interval[k] = {lo, hi};
    }
    return out;
}

namespace {

/// The outline centred on the crater's centroid, in units of D_area / 2, closed.
render::FigureSeries normalised_outline(const morphology::CraterMeasurement& c, int color)
{
    render::FigureSeries s;
    s.marker = render::Marker::None;
    s.line = true;
    s.color = color;
    const double half = 0.5 * c.metrics.d_area_m;
    if (!(half > 0) || c.outline.empty()) return s;
    for (std::size_t i = 0; i <= c.outline.size(); ++i) {
        const morphology::PlanePoint& p = c.outline[i % c.outline.size()];
        s.x.push_back((p.x_m - c.metrics.centroid_x_m) / half);
        s.y.push_back((p.z_m - c.metrics.centroid_z_m) / half);
    }
    return s;
}

render::FigurePanel outline_panel(const std::string& title)
{
    render::FigurePanel p;
    p.title = title;
    p.x_label = "x / (D_{area}/2)";
    p.y_label = "z / (D_{area}/2)";
    // A frame of +-1.8 (outlines of aspect up to ~3) so that every panel has the same scale.
    render::FigureSeries frame;
    frame.marker = render::Marker::None;
    frame.x = {-1.8, 1.8};
    frame.y = {-1.8, 1.8};
    p.series.push_back(frame);
    return p;
}

}  // namespace

void write_compare_figure(const morphology::CraterMeasurement& query, const std::string& query_name,
                          const CompareResult& result, const std::string& path)
{
    render::Figure fig;
    fig.title = "Inverse match: " + query_name + " and the closest simulated craters";
    render::FigurePanel q = outline_panel("the crater (" + query_name + ")");
    q.series.push_back(normalised_outline(query, 0));
    q.notes.push_back("D_area " + format_sig(query.metrics.d_area_m, 3) + " m");
    fig.panels.push_back(std::move(q));
    const std::size_t shown = std::min<std::size_t>(result.matches.size(), 5);
    for (std::size_t i = 0; i < shown; ++i) {
        const CompareMatch& m = result.matches[i];
        render::FigurePanel p = outline_panel("#" + std::to_string(i + 1) + " " + m.case_name + " (distance " +
                                              format_sig(m.distance, 2) + ")");
        try {
            io::RunFile run = io::read_run_file(m.run_path);
            const morphology::CraterAnalysis a = analyze_run(run, m.run_path);
            if (a.crater.status == morphology::CraterStatus::Found)
                p.series.push_back(normalised_outline(a.crater, static_cast<int>(i + 1)));
            else p.notes.push_back("no crater in " + m.run_path);
        } catch (const std::exception& e) {
            p.notes.push_back("run file unreadable: " + std::string(e.what()).substr(0, 60));
        }
        p.notes.push_back(m.crater_class + (m.fate.empty() ? "" : ", " + m.fate));
        p.notes.push_back("alpha " + format_sig(m.conditions[0], 3) + " deg, Fr " + format_sig(m.conditions[1], 3));
        fig.panels.push_back(std::move(p));
    }
    fig.columns = 3;
    fig.footer.push_back(std::to_string(result.candidates) +
                         " simulated craters compared; each outline centred on its centroid, scaled by D_area/2");
    fig.width_px = 1500;
    fig.height_px = shown >= 3 ? 1000 : 560;
    render::write_figure(fig, path);
}

}  // namespace cratersim::pipeline
