// SPDX-License-Identifier: MIT
// `cratersim plot SUMMARY.csv --chart NAME [--out FILE.png|FILE.svg] [--json]`: a chart of a
// sweep's results (pipeline/sweep_charts.h), with the command that made it in the file (PNG text
// chunk, SVG <desc>). A chart with nothing to draw is a warning and exit 0, no file.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "app/command.h"
#include "app/validators.h"
#include "core/errors.h"
#include "core/format.h"
#include "core/log.h"
#include "core/output_file.h"
#include "core/report.h"
#include "core/version.h"
#include "pipeline/sweep_charts.h"
#include "render/chart.h"

namespace cratersim::app {

namespace {

struct PlotOptions {
    std::string summary_path;
    std::string chart;
    std::string out;  // empty: SUMMARY's folder / NAME.png
    bool json = false;
};

/// An argument as a POSIX shell reads it back (quoted where it has to be).
std::string shell_word(const std::string& s)
{
    if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=.,/:@%") ==
                          std::string::npos)
        return s;
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

int plot(const PlotOptions& o)
{
    const auto& names = pipeline::sweep_chart_names();
    bool known = false;
    for (const std::string& n : names) known = known || n == o.chart;
    if (!known) {
        std::string allowed;
        for (const std::string& n : names) allowed += (allowed.empty() ? "" : ", ") + n;
        throw InputError(std::vector<Diagnostic>{
            Diagnostic{"", 0, "--chart", "'" + o.chart + "': no such chart (allowed " + allowed + ")"}});
    }
    const std::string out =
        o.out.empty() ? (std::filesystem::path(o.summary_path).parent_path() / (o.chart + ".png")).string() : o.out;
    const std::string ext = std::filesystem::path(out).extension().string();
    if (ext != ".png" && ext != ".svg")
        throw InputError(std::vector<Diagnostic>{
            Diagnostic{"", 0, "--out", out + ": unknown file type '" + ext + "' (allowed .png, .svg)"}});
    check_output_file(out, "--out");

    const pipeline::SummaryTable summary = pipeline::read_summary_csv(o.summary_path);
    pipeline::SweepChart chart = pipeline::build_sweep_chart(summary, o.chart);
    const std::string command =
        "cratersim plot " + shell_word(o.summary_path) + " --chart " + o.chart + " --out " + shell_word(out);
    if (chart.drawable) {
        chart.figure.metadata = {{"Title", chart.figure.title},
                                 {"Software", std::string("cratersim ") + kVersion + " (" + kGitHash + ")"},
                                 {"Source", o.summary_path},
                                 {"Comment", command}};
        render::write_figure(chart.figure, out);
    } else {
        std::string why;  // the first note says what the chart needs
        for (const std::string& n : chart.notes) why += (why.empty() ? "" : "; ") + n;
        log_warn("plot " + o.chart + ": nothing to draw from " + o.summary_path + ", no file written: " + why);
    }

    Report report;
    report.add("chart", o.chart);
    report.add("summary", o.summary_path);
    report.add("out", chart.drawable ? out : std::string());
    report.add("written", chart.drawable);
    report.add("cases", static_cast<std::int64_t>(chart.cases));
    report.add("done", static_cast<std::int64_t>(chart.done));
    report.add("rows", static_cast<std::int64_t>(chart.rows));
    for (const auto& [k, v] : chart.values) report.add(k, v);
    std::string notes;
    for (const std::string& n : chart.notes) notes += (notes.empty() ? "" : "; ") + n;
    report.add("notes", notes);
    report.add("command", command);
    if (o.json) {
        std::fputs(report.to_json().c_str(), stdout);
    } else if (chart.drawable) {
        std::printf("chart:      %s\n", out.c_str());
        std::printf("cases:      %zu plotted (%zu done of %zu)\n", chart.cases, chart.done, chart.rows);
        for (const auto& [k, v] : chart.values) std::printf("%-11s %s\n", (k + ":").c_str(), format_sig(v, 6).c_str());
        for (const std::string& n : chart.notes) std::printf("note:       %s\n", n.c_str());
    }
    return 0;
}

}  // namespace

void add_plot_command(CLI::App& cli, Registry& registry)
{
    auto o = std::make_shared<PlotOptions>();
    std::string names;
    for (const std::string& n : pipeline::sweep_chart_names()) names += (names.empty() ? "" : ", ") + n;
    CLI::App* sub = cli.add_subcommand(
        "plot", "A chart of a sweep's results from its summary (DIR/summary.csv of `cratersim sweep`): PNG or SVG");
    sub->add_option("summary", o->summary_path, "Sweep summary (CSV)")->required()->check(readable_file());
    sub->add_option("--chart", o->chart, "Which chart: " + names)->required();
    sub->add_option("--out", o->out, "Chart file, .png or .svg (default: the summary's folder / CHART.png)");
    sub->add_flag("--json", o->json, "Print {chart, out, cases, notes, ...} as one JSON object on stdout");
    registry.push_back({sub, [o] { return plot(*o); }});
}

}  // namespace cratersim::app
