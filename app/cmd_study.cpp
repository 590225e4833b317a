// SPDX-License-Identifier: MIT
// `cratersim study speed-accuracy STUDY.toml [--out DIR]`: the reference on several bed seeds and
// the settings that trade accuracy for speed (pipeline/study.h), run as a sweep (resumable, side by
// side), then DIR/study.csv and the chart DIR/speed_accuracy.png / .svg.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "app/command.h"
#include "app/sweep_progress.h"
#include "app/validators.h"
#include "core/errors.h"
#include "core/format.h"
#include "core/log.h"
#include "core/output_file.h"
#include "pipeline/study.h"
#include "pipeline/sweep.h"

namespace cratersim::app {

namespace {

struct StudyOptions {
    std::string study_path;
    std::string out;  // empty: ./<study file's stem>
    std::string cache_dir;
    int threads = -1;
    int jobs = 0;
    bool report_only = false;  // --report: no runs, the study's files from what is there
    bool json = false;
};

std::string command_line(const StudyOptions& o, const std::string& out)
{
    return "cratersim study speed-accuracy " + o.study_path + " --out " + out;
}

int study(const StudyOptions& o)
{
    namespace fs = std::filesystem;
    const std::string out = o.out.empty() ? fs::path(o.study_path).stem().string() : o.out;
    const pipeline::StudyPlan plan = pipeline::load_study(o.study_path, out);
    log_info("study: " + o.study_path + ": " + std::to_string(plan.settings.size()) + " settings (the reference on " +
             std::to_string(plan.settings.front().seeds.size()) + " bed seeds), " + std::to_string(plan.cases.size()) +
             " cases into " + out);
    pipeline::prepare_study_folder(plan);
    bool incomplete = false;
    if (!o.report_only) {
        pipeline::SweepOptions so;
        so.cache_dir = o.cache_dir;
        so.threads = o.threads;
        so.jobs = o.jobs;
        const pipeline::SweepResult r = run_sweep_with_progress(plan.sweep, so, "study");
        if (r.interrupted) {
            log_warn("study: interrupted; the cases in flight are in their checkpoints: continue with `" +
                     command_line(o, out) + "`");
            return 130;
        }
        incomplete = r.lost > 0;
    } else {
        pipeline::write_sweep_summary(plan.sweep);
    }
    const pipeline::SummaryTable summary = pipeline::read_summary_csv((fs::path(out) / "summary.csv").string());
    const pipeline::StudyResult result = pipeline::evaluate_study(plan, summary);
    const std::string csv = (fs::path(out) / "study.csv").string();
    write_text_atomically(csv, pipeline::study_csv(result));
    const std::string png = (fs::path(out) / "speed_accuracy.png").string();
    const std::string svg = (fs::path(out) / "speed_accuracy.svg").string();
    pipeline::write_study_chart(result, png, command_line(o, out));
    pipeline::write_study_chart(result, svg, command_line(o, out));
    Report report = pipeline::study_report(result);
    report.add("study_csv", csv);
    report.add("chart_png", png);
    report.add("chart_svg", svg);
    if (o.json) {
        std::fputs(report.to_json().c_str(), stdout);
    } else {
        std::printf("%-28s %10s %8s %10s  %s\n", "setting", "wall (s)", "speedup", "err/tol", "verdict");
        for (const pipeline::StudySettingResult& s : result.settings) {
            std::string verdict = s.reference ? "reference" : s.free ? "free (inside the tolerance)" : "";
            if (!s.reference && !s.free && s.failures.empty()) {
                verdict = "outside the tolerance";
                // The metric whose mean is furthest outside.
                std::size_t worst = s.errors.size();
                for (std::size_t m = 0; m < s.errors.size(); ++m)
                    if (std::isfinite(s.errors[m].normalized) &&
                        (worst == s.errors.size() || s.errors[m].normalized > s.errors[worst].normalized))
                        worst = m;
                if (worst < s.errors.size())
                    verdict += " (" + pipeline::study_metrics()[worst].column + ": mean off by " +
                               format_sig(s.errors[worst].normalized, 3) + " x its tolerance)";
            }
            for (const std::string& f : s.failures) verdict += (verdict.empty() ? "" : "; ") + f;
            if (s.pareto) verdict += " [Pareto]";
            std::printf("%-28s %10s %8s %10s  %s\n", s.name.c_str(), format_sig(s.wall_time_s, 4).c_str(),
                        s.reference ? "1" : format_sig(s.speedup, 3).c_str(), format_sig(s.normalized_error, 3).c_str(),
                        verdict.c_str());
        }
        std::printf("study:      %s\nchart:      %s, %s\n", csv.c_str(), png.c_str(), svg.c_str());
    }
    // Failed settings are results of a study (where a method fails), not errors of the command;
    // cases whose processes died (lost: they run again next time) are.
    return incomplete ? 1 : 0;
}

}  // namespace

void add_study_command(CLI::App& cli, Registry& registry)
{
    CLI::App* sub = cli.add_subcommand("study", "Studies over many runs: speed-accuracy");
    sub->require_subcommand(1);
    auto o = std::make_shared<StudyOptions>();
    CLI::App* sa = sub->add_subcommand(
        "speed-accuracy",
        "A faithful reference on several bed seeds and settings that trade accuracy for speed, run as a sweep "
        "(resumable, cases side by side); each metric's error against the reference's seed spread, DIR/study.csv "
        "and the chart DIR/speed_accuracy.png/.svg (wall time against error, Pareto front, failures named)");
    sa->add_option("study", o->study_path, "Study file (TOML; docs/studies.md)")->required()->check(readable_file());
    sa->add_option("--out", o->out, "Folder for the cases, runs, summary and study (default: the study file's name)");
    sa->add_option("--cache-dir", o->cache_dir,
                   "Bed cache folder (default: $CRATERSIM_BED_CACHE, else ~/.cache/cratersim/beds)");
    sa->add_option("--threads", o->threads, "OpenMP threads per case (0: all); results do not depend on it")
        ->check(CLI::Range(0, 1024));
    sa->add_option("--jobs", o->jobs, "Cases at once, each in its own process; default: one per core")
        ->check(CLI::Range(1, 1024));
    sa->add_flag("--report", o->report_only,
                 "Run nothing: write the summary, study.csv and the chart from the run files in DIR");
    sa->add_flag("--json", o->json, "Print the result as one JSON object on stdout");
    registry.push_back({sa, [o] { return study(*o); }});
}

}  // namespace cratersim::app
