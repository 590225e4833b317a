// SPDX-License-Identifier: MIT
// Sweep charts from a summary CSV (pipeline/sweep_charts.h): the CSV read by column name with
// quotes, clear refusals, every chart written as PNG and SVG, the shape x fate counts, the fitted
// penetration exponent, too few cases, and the command line in the file's metadata.
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "pipeline/sweep_charts.h"
#include "render/chart.h"
#include "render/image.h"
#include "tests/support/test_support.h"

namespace cratersim::pipeline {
namespace {

using testing::TempDir;

/// A summary built row by row from named values; columns in the order first seen (not the
/// sweep's order: the reader goes by name).
class SummaryBuilder {
public:
    void row(const std::map<std::string, std::string>& values)
    {
        for (const auto& [k, v] : values)
            if (std::find(columns_.begin(), columns_.end(), k) == columns_.end()) columns_.push_back(k);
        rows_.push_back(values);
    }
    std::string csv() const
    {
        std::string out;
        for (std::size_t k = 0; k < columns_.size(); ++k) out += (k ? "," : "") + columns_[k];
        out += "\n";
        for (const auto& r : rows_) {
            for (std::size_t k = 0; k < columns_.size(); ++k) {
                const auto it = r.find(columns_[k]);
                out += (k ? "," : "") + (it == r.end() ? std::string() : it->second);
            }
            out += "\n";
        }
        return out;
    }

private:
    std::vector<std::string> columns_;
    std::vector<std::map<std::string, std::string>> rows_;
};

std::string num(double v)
{
    char b[64];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
}

constexpr double kDp_m = 0.025, kC = 0.02, kExponent = 3.0;

/// 3 packing fractions x 2 angles x 2 speeds x 2 spins, every fate, class and spin axis present,
/// delta_y = c X phi^-3, and one failed row (not plotted).
std::string synthetic_summary()
{
    const std::vector<std::string>& fates = fate_names();
    const std::vector<std::string>& classes = crater_class_names();
    const char* axes[] = {"vertical", "transverse", "impact_direction"};
    SummaryBuilder b;
    int k = 0;
    for (double phi : {0.55, 0.60, 0.64})
        for (double alpha : {30.0, 60.0})
            for (double u : {1.0, 3.0})
                for (double nu : {0.0, 0.8}) {
                    // H (total_drop_m) as given, not h + delta_y: X = D_p^(2/3) H^(1/3) exactly.
                    const double H = u * u / (2 * 9.81), fr = u * u / (9.81 * kDp_m);
                    const double x = std::cbrt(kDp_m * kDp_m * H), dy = kC * x * std::pow(phi, -kExponent);
                    const double d = 0.0408 * std::pow(H, 0.25);
                    b.row({{"case", "case-" + std::to_string(++k)},
                           {"status", "done"},
                           {"impact.alpha_deg", num(alpha)},
                           {"alpha_deg", num(alpha)},
                           {"speed_m_s", num(u)},
                           {"froude", num(fr)},
                           {"spin_nu", num(nu)},
                           {"spin_axis", axes[k % 3]},
                           {"packing_fraction", num(phi)},
                           {"projectile_diameter_m", num(kDp_m)},
                           {"uehara_prefactor", "0.0408"},
                           {"fate", fates[k % fates.size()]},
                           {"crater_class", classes[k % classes.size()]},
                           {"delta_x_over_dp", num(0.5 + 0.1 * nu)},
                           {"delta_y_over_dp", num(dy / kDp_m)},
                           {"delta_z_over_dp", num(k % 3 == 0 ? 0.2 * nu : -0.05 * nu)},
                           {"penetration_depth_m", num(dy)},
                           {"total_drop_m", num(H)},
                           {"d_eq_m", num(0.5 * d)},
                           {"d_area_m", num(d)},
                           {"l_x_m", num(d * (1.0 + 0.1 * (k % 4)))},
                           {"l_z_m", num(d)},
                           {"max_depth_m", num(0.4 * d)},
                           {"bed_diameter_m", num(0.1 + 0.02 * (k % 4))},
                           {"error", ""}});
                }
    b.row({{"case", "case-99"}, {"status", "failed"}, {"error", "\"unstable, \"\"dt\"\" too large\""}});
    return b.csv();
}

TEST(SummaryCsv, ReadsQuotedFieldsByName)
{
    TempDir dir;
    const std::string path = dir.write("s.csv",
                                       "status,case,\"note, quoted\",value\r\n"
                                       "done,case-0001,\"a, \"\"b\"\"\nc\",1.5\r\n"
                                       "\n"
                                       "failed,case-0002,,\n"
                                       "done,case-0003\n");
    const SummaryTable t = read_summary_csv(path);
    ASSERT_EQ(t.header.size(), 4u);
    ASSERT_EQ(t.rows.size(), 3u);
    const std::size_t note = t.column("note, quoted", "test"), value = t.column("value", "test");
    EXPECT_EQ(t.text(t.rows[0], note), "a, \"b\"\nc");
    EXPECT_DOUBLE_EQ(t.number(t.rows[0], value), 1.5);
    EXPECT_EQ(t.text(t.rows[1], *t.find("case")), "case-0002");
    EXPECT_TRUE(std::isnan(t.number(t.rows[1], value)));  // empty: no value
    EXPECT_EQ(t.text(t.rows[2], value), "");  // a short row is padded
    EXPECT_EQ(t.rows[1].line, 5);  // after the quoted newline and the blank line
}

TEST(SummaryCsv, MissingColumnNamesTheFileAndTheColumn)
{
    TempDir dir;
    std::string csv = synthetic_summary();
    const std::size_t at = csv.find("froude");
    csv.replace(at, 6, "fr");
    const std::string path = dir.write("summary.csv", csv);
    const SummaryTable t = read_summary_csv(path);
    try {
        build_sweep_chart(t, "alpha-fr");
        FAIL() << "no error";
    } catch (const InputError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find(path), std::string::npos) << m;
        EXPECT_NE(m.find("froude"), std::string::npos) << m;
        EXPECT_NE(m.find("alpha-fr"), std::string::npos) << m;
    }
    EXPECT_THROW(build_sweep_chart(t, "no-such-chart"), InputError);
    try {
        build_sweep_chart(t, "no-such-chart");
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("shape-fate"), std::string::npos) << e.what();  // the allowed names
    }
}

TEST(SummaryCsv, BadContentsAreRefused)
{
    TempDir dir;
    EXPECT_THROW(read_summary_csv(dir.write("a.csv", "case,status\n\"open,done\n")), InputError);
    EXPECT_THROW(read_summary_csv(dir.write("b.csv", "")), InputError);
    EXPECT_THROW(read_summary_csv(dir.write("c.csv", "case,case\n")), InputError);
    EXPECT_THROW(read_summary_csv(dir.write("d.csv", "case,status\na,done,extra\n")), InputError);
    EXPECT_THROW(read_summary_csv(dir.file("missing.csv")), IoError);
    const SummaryTable t =
        read_summary_csv(dir.write("e.csv", "case,status,fate,crater_class\na,done,flying,circle\n"));
    try {
        count_shape_fate(t);
        FAIL() << "no error";
    } catch (const InputError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("e.csv:2"), std::string::npos) << m;
        EXPECT_NE(m.find("fate"), std::string::npos) << m;
        EXPECT_NE(m.find("ricochet"), std::string::npos) << m;  // the allowed values
    }
    const SummaryTable n = read_summary_csv(dir.write("f.csv", "case,status,froude\na,done,fast\n"));
    EXPECT_THROW(n.number(n.rows[0], 2), InputError);
}

// Distinct colours in a picture (a chart has many: axes, text, markers of several colours).
std::size_t colour_count(const render::Image& im)
{
    std::set<std::uint32_t> seen;
    for (int y = 0; y < im.height; y += 2)
        for (int x = 0; x < im.width; x += 2) {
            const render::Rgb c = im.pixel(x, y);
            seen.insert((std::uint32_t(c[0]) << 16) | (std::uint32_t(c[1]) << 8) | c[2]);
            if (seen.size() > 50) return seen.size();
        }
    return seen.size();
}

TEST(SweepCharts, EveryChartIsWrittenAsPngAndSvg)
{
    TempDir dir;
    const SummaryTable t = read_summary_csv(dir.write("summary.csv", synthetic_summary()));
    ASSERT_EQ(sweep_chart_names().size(), 10u);
    for (const std::string& name : sweep_chart_names()) {
        SweepChart c = build_sweep_chart(t, name);
        EXPECT_TRUE(c.drawable) << name;
        EXPECT_EQ(c.cases, 24u) << name;
        EXPECT_EQ(c.done, 24u) << name;
        EXPECT_EQ(c.rows, 25u) << name;
        ASSERT_FALSE(c.figure.footer.empty()) << name;
        EXPECT_EQ(c.figure.footer[0].rfind("N = 24 cases", 0), 0u) << c.figure.footer[0];
        c.figure.metadata = {{"Title", c.figure.title}, {"Comment", "cratersim plot summary.csv --chart " + name}};
        const std::string png = dir.file(name + ".png"), svg = dir.file(name + ".svg");
        render::write_figure(c.figure, png);
        render::write_figure(c.figure, svg);
        const render::Image im = render::read_png(png);
        EXPECT_EQ(im.width, c.figure.width_px) << name;
        EXPECT_GT(colour_count(im), 5u) << name;
        const std::string text = testing::read_file(svg);
        EXPECT_NE(text.find("<title>" + c.figure.title.substr(0, 20)), std::string::npos) << name;
        EXPECT_NE(text.find("--chart " + name + "</desc>"), std::string::npos) << name;
    }
    EXPECT_EQ(dir.entries().size(), 1u + 2u * sweep_chart_names().size());  // no temporaries left
}

TEST(SweepCharts, ShapeFateCountsAreRight)
{
    TempDir dir;
    const SummaryTable t = read_summary_csv(dir.write("s.csv",
                                                      "case,status,crater_class,fate\n"
                                                      "a,done,circle,penetration\n"
                                                      "b,done,circle,penetration\n"
                                                      "c,done,tadpole,ricochet\n"
                                                      "d,done,circle,ricochet\n"
                                                      "e,failed,circle,penetration\n"
                                                      "f,done,,penetration\n"
                                                      "g,done,goutte,\"subsurface_glide\"\n"));
    const ShapeFateMatrix m = count_shape_fate(t);
    EXPECT_EQ(m.total, 5u);
    const auto at = [&](const std::string& c, const std::string& f) {
        const auto ci = std::find(m.classes.begin(), m.classes.end(), c) - m.classes.begin();
        const auto fi = std::find(m.fates.begin(), m.fates.end(), f) - m.fates.begin();
        return std::pair<std::size_t, std::size_t>(ci, fi);
    };
    const auto [c1, f1] = at("circle", "penetration");
    EXPECT_EQ(m.counts[c1][f1], 2u);
    EXPECT_DOUBLE_EQ(m.percent(c1, f1), 40.0);
    EXPECT_EQ(m.counts[at("tadpole", "ricochet").first][at("tadpole", "ricochet").second], 1u);
    EXPECT_EQ(m.counts[at("circle", "ricochet").first][at("circle", "ricochet").second], 1u);
    EXPECT_EQ(m.counts[at("goutte", "subsurface_glide").first][at("goutte", "subsurface_glide").second], 1u);
    std::size_t sum = 0;
    for (const auto& row : m.counts)
        for (std::size_t n : row) sum += n;
    EXPECT_EQ(sum, 5u);
    const SweepChart c = build_sweep_chart(t, "shape-fate");
    EXPECT_EQ(c.cases, 5u);
    ASSERT_EQ(c.figure.panels.size(), 1u);
    bool found = false;
    for (const render::FigureCell& cell : c.figure.panels[0].cells) found = found || cell.text == "2 (40 %)";
    EXPECT_TRUE(found);
}

TEST(SweepCharts, PenetrationFitRecoversTheExponent)
{
    std::vector<double> dy, x, phi;
    for (double p : {0.55, 0.58, 0.61, 0.64})
        for (double xv : {0.01, 0.02, 0.05}) {
            x.push_back(xv);
            phi.push_back(p);
            dy.push_back(kC * xv * std::pow(p, -kExponent));
        }
    const PenetrationFit fit = fit_penetration_exponent(dy, x, phi);
    EXPECT_TRUE(fit.fitted);
    EXPECT_EQ(fit.distinct_phi, 4u);
    EXPECT_EQ(fit.points, 12u);
    EXPECT_NEAR(fit.n, kExponent, 1e-9 * kExponent);
    EXPECT_NEAR(std::exp(fit.log_c), kC, 1e-9 * kC);

    // One packing fraction: nothing to fit, the earlier n = 9/2.
    const PenetrationFit one = fit_penetration_exponent({1e-3, 2e-3}, {0.01, 0.02}, {0.6, 0.6});
    EXPECT_FALSE(one.fitted);
    EXPECT_EQ(one.n, 4.5);

    // Through the chart: the synthetic summary's delta_y = c X phi^-3.
    TempDir dir;
    const SummaryTable t = read_summary_csv(dir.write("summary.csv", synthetic_summary()));
    const SweepChart c = build_sweep_chart(t, "penetration");
    double n = 0;
    for (const auto& [k, v] : c.values)
        if (k == "n") n = v;
    EXPECT_NEAR(n, kExponent, 1e-9 * kExponent);
    EXPECT_NE(c.figure.title.find("n = 3 "), std::string::npos) << c.figure.title;
    EXPECT_NE(c.figure.title.find("9/2"), std::string::npos) << c.figure.title;
}

TEST(SweepCharts, TooFewCasesAreSaidNotFatal)
{
    TempDir dir;
    // No done row: nothing to draw, and what the chart needs.
    std::string csv = synthetic_summary();
    for (std::size_t at = csv.find(",done,"); at != std::string::npos; at = csv.find(",done,"))
        csv.replace(at, 6, ",pending,");
    const SummaryTable none = read_summary_csv(dir.write("none.csv", csv));
    for (const std::string& name : sweep_chart_names()) {
        const SweepChart c = build_sweep_chart(none, name);
        EXPECT_FALSE(c.drawable) << name;
        EXPECT_EQ(c.cases, 0u) << name;
        EXPECT_FALSE(c.needs.empty()) << name;
    }
    // One done row: drawn, with notes saying what is missing for the line and the fit.
    SummaryBuilder b;
    b.row({{"case", "a"},
           {"status", "done"},
           {"penetration_depth_m", "0.004"},
           {"total_drop_m", "0.1"},
           {"projectile_diameter_m", "0.025"},
           {"packing_fraction", "0.6"},
           {"d_area_m", "0.03"},
           {"d_eq_m", "0.02"},
           {"uehara_prefactor", "0.04"}});
    const SummaryTable one = read_summary_csv(dir.write("one.csv", b.csv()));
    for (const std::string& name : {std::string("penetration"), std::string("deq-h")}) {
        SweepChart c = build_sweep_chart(one, name);
        EXPECT_TRUE(c.drawable) << name;
        EXPECT_EQ(c.cases, 1u) << name;
        bool said = false;
        for (const std::string& n : c.notes) said = said || n.rfind("too few cases", 0) == 0;
        EXPECT_TRUE(said) << name;
        render::write_figure(c.figure, dir.file(name + ".png"));
        EXPECT_GT(colour_count(render::read_png(dir.file(name + ".png"))), 3u);
    }
}

// A convergence series in bed size (datasets/sweeps/convergence_fig4b.toml): the live region's
// diameter where the far bed is held, the bed's otherwise; the cases in size order, ±3 % bands
// around the largest bed's values, and the cases whose crater reached the held bed's band marked.
TEST(SweepCharts, BedSizeChartFollowsTheLiveRegion)
{
    // A done case of the 400 mm bed with live region `live` (m) and crater length `lx` (m).
    const auto convergence_row = [](int k, double live, double lx, const std::string& fate) {
        return std::map<std::string, std::string>{{"case", "case-" + std::to_string(k)},
                                                  {"status", "done"},
                                                  {"bed_diameter_m", "0.4"},
                                                  {"live_diameter_m", num(live)},
                                                  {"projectile_diameter_m", num(kDp_m)},
                                                  {"l_x_m", num(lx)},
                                                  {"l_z_m", "0.076"},
                                                  {"d_area_m", "0.072"},
                                                  {"max_depth_m", "0.040"},
                                                  {"delta_x_over_dp", "1.4"},
                                                  {"delta_y_over_dp", "1.5"},
                                                  {"crater_class", "circle"},
                                                  {"fate", fate}};
    };
    SummaryBuilder b;
    const double live[3] = {0.205, 0.125, 0.155};  // out of order: the chart sorts
    const double lx[3] = {0.080, 0.0769, 0.0785}, clear[3] = {0.03, 0.004, 0.02};
    for (int k = 0; k < 3; ++k) {
        auto row = convergence_row(k + 1, live[k], lx[k], k == 1 ? "partial_burying" : "penetration");
        row["live_clearance_m"] = num(clear[k]);
        row["grain_diameter_m"] = "0.0025";
        b.row(row);
    }
    b.row({{"case", "case-4"}, {"status", "done"}, {"bed_diameter_m", "0.1"}});  // no metrics: left out
    TempDir dir;
    const SweepChart c = build_sweep_chart(read_summary_csv(dir.write("s.csv", b.csv())), "bed-size");
    ASSERT_TRUE(c.drawable);
    EXPECT_EQ(c.cases, 3u);
    ASSERT_EQ(c.figure.panels.size(), 4u);
    const render::FigurePanel& size = c.figure.panels[0];
    ASSERT_GE(size.series.size(), 4u);
    EXPECT_EQ(size.series[0].x, (std::vector<double>{125.0, 155.0, 205.0}));
    EXPECT_NEAR(size.series[0].y[0], 76.9, 1e-9);
    EXPECT_NEAR(size.series[0].y[2], 80.0, 1e-9);
    ASSERT_EQ(size.y_bands.size(), 3u);
    EXPECT_NEAR(size.y_bands[0].first, 80.0 * 0.97, 1e-9);  // L_x of the largest region, -3 %
    EXPECT_NEAR(size.y_bands[0].second, 80.0 * 1.03, 1e-9);
    // The 125 mm case came within 5 grain diameters (12.5 mm) of the held bed: marked.
    const render::FigureSeries& marked = size.series.back();
    EXPECT_EQ(marked.marker, render::Marker::Cross);
    EXPECT_EQ(marked.x, (std::vector<double>{125.0, 125.0, 125.0}));
    // delta_y and delta_x in mm (over D_p in the summary).
    EXPECT_NEAR(c.figure.panels[1].series[1].y[0], 1.5 * kDp_m * 1e3, 1e-9);
    // Fate as a category: partial burying (index 0) at 125 mm, penetration after.
    const render::FigureSeries& fate = c.figure.panels[3].series[0];
    EXPECT_EQ(fate.y[0], 0.0);
    EXPECT_EQ(fate.y[1], 1.0);
    bool band_note = false, left_note = false;
    for (const std::string& n : c.notes) {
        band_note = band_note || n.find("1 case reached the band") != std::string::npos;
        left_note = left_note || n.find("1 done case without") != std::string::npos;
    }
    EXPECT_TRUE(band_note);
    EXPECT_TRUE(left_note);
    render::write_figure(c.figure, dir.file("bed-size.png"));
    EXPECT_GT(colour_count(render::read_png(dir.file("bed-size.png"))), 5u);

    // A second bed at 205 mm and one at 125 mm (bed seeds): every case a point, the line through
    // each size's mean, the band the largest size's mean ± max(the widest seed spread, 3 %).
    SummaryBuilder r;
    const double lx2[5] = {0.080, 0.0769, 0.0785, 0.084, 0.0749};  // 205, 125, 155, 205, 125 mm
    const double live2[5] = {0.205, 0.125, 0.155, 0.205, 0.125};
    for (int k = 0; k < 5; ++k) r.row(convergence_row(k + 1, live2[k], lx2[k], "penetration"));
    const SweepChart seeds = build_sweep_chart(read_summary_csv(dir.write("seeds.csv", r.csv())), "bed-size");
    EXPECT_EQ(seeds.cases, 5u);
    // Five cases at three sizes: enough for a series; four cases at two sizes are not.
    for (const std::string& n : seeds.notes) EXPECT_EQ(n.find("fewer than three bed sizes"), std::string::npos) << n;
    SummaryBuilder two;
    for (int k : {1, 2, 4, 5}) two.row(convergence_row(k, live2[k - 1], lx2[k - 1], "penetration"));
    const SweepChart pair = build_sweep_chart(read_summary_csv(dir.write("two.csv", two.csv())), "bed-size");
    EXPECT_EQ(pair.cases, 4u);
    bool too_few = false;
    for (const std::string& n : pair.notes)
        too_few = too_few || n.find("fewer than three bed sizes") != std::string::npos;
    EXPECT_TRUE(too_few);
    const render::FigurePanel& sp = seeds.figure.panels[0];
    EXPECT_EQ(sp.series[0].x, (std::vector<double>{125.0, 125.0, 155.0, 205.0, 205.0}));
    EXPECT_FALSE(sp.series[0].line);  // the points
    EXPECT_EQ(sp.series[1].x, (std::vector<double>{125.0, 155.0, 205.0}));  // the means
    EXPECT_NEAR(sp.series[1].y[0], 0.5 * (76.9 + 74.9), 1e-9);
    EXPECT_TRUE(sp.series[1].line);
    // L_x: mean 82 mm at 205, widest spread 4 mm (there; 2 mm at 125) > 3 % (2.46 mm).
    EXPECT_NEAR(sp.y_bands[0].first, 82.0 - 4.0, 1e-9);
    EXPECT_NEAR(sp.y_bands[0].second, 82.0 + 4.0, 1e-9);
    // L_z: no spread, 3 % of 76 mm.
    EXPECT_NEAR(sp.y_bands[1].second - sp.y_bands[1].first, 2 * 0.03 * 76.0, 1e-9);
}

TEST(SweepCharts, PngCarriesTheCommandLine)
{
    TempDir dir;
    render::Figure f;
    f.title = "t";
    render::FigurePanel p;
    p.series.push_back({"s", {1, 2, 3}, {1, 4, 9}, render::Marker::Circle, true, false, 0, 1.0});
    f.panels.push_back(p);
    f.metadata = {{"Title", "t"}, {"Comment", "cratersim plot 'a b.csv' --chart alpha-fr"}, {"Source", "φ.csv"}};
    const std::string path = dir.file("m.png");
    render::write_figure(f, path);
    const auto text = render::read_png_text(path);
    ASSERT_EQ(text.size(), 3u);
    EXPECT_EQ(text[1].first, "Comment");
    EXPECT_EQ(text[1].second, "cratersim plot 'a b.csv' --chart alpha-fr");
    EXPECT_EQ(text[2].second, "φ.csv");  // UTF-8: an iTXt chunk
    EXPECT_GT(render::read_png(path).width, 0);  // still a PNG a decoder reads (CRCs right)
    EXPECT_THROW(render::write_figure(f, dir.file("m.jpg")), InputError);
}

}  // namespace
}  // namespace cratersim::pipeline
