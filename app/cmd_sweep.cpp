// SPDX-License-Identifier: MIT
// `cratersim sweep SWEEP.toml [--out DIR]`: many impacts from one file (pipeline/sweep.h), with a
// line per case (done / total, failures, wall time, time left), each case's progress line, and
// SIGINT/SIGTERM turned into a checkpoint of the case in flight.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include "app/command.h"
#include "app/interrupt.h"
#include "app/sweep_progress.h"
#include "app/validators.h"
#include "core/errors.h"
#include "core/format.h"
#include "core/log.h"
#include "core/report.h"
#include "core/scene.h"
#include "pipeline/bed_cache.h"
#include "pipeline/sweep.h"
#include "pipeline/sweep_mpi.h"

namespace cratersim::app {

namespace {

struct SweepOptions {
    std::string sweep_path;
    std::string out;  // empty: ./<sweep file's stem>
    std::string cache_dir;  // empty: default_bed_cache_dir()
    int threads = -1;
    int jobs = 0;  // 0: chosen by pipeline::resolve_jobs
    std::size_t only_case = 0;  // --case K (from 1); 0: all
    bool plan_only = false;  // --plan
    bool summary_only = false;  // --summary
    bool render = false;
    bool json = false;
};

/// A worker rank of an MPI sweep: a line per case (its job's progress lines would interleave with
/// the other ranks'), and SIGTERM (what mpirun sends on Ctrl-C) while a case steps turned into a
/// checkpoint.
class RankProgress final : public pipeline::SweepObserver {
public:
    RankProgress()
    {
        for (const char* v : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK", "SLURM_PROCID"})
            if (const char* r = std::getenv(v)) {
                prefix_ = "sweep: rank " + std::string(r) + ": ";
                break;
            }
    }
    void case_started(const pipeline::SweepCase& c, std::size_t, std::size_t) override
    {
        log_info(prefix_ + c.name + ": " + c.label());
    }
    void case_ended(const pipeline::SweepCase& c, const std::string& status, const std::string& why,
                    double wall_s) override
    {
        log_info(prefix_ + c.name + " " + status + (why.empty() ? "" : ": " + why) + " in " +
                 pipeline::clock_text(wall_s));
    }
    void impact_started(const sim::ImpactRun&, bool) override { guard_.emplace(); }
    void impact_finished(const sim::ImpactRun&) override { guard_.reset(); }
    bool stop_requested() override { return guard_ && InterruptGuard::requested(); }

private:
    std::string prefix_ = "sweep: ";
    std::optional<InterruptGuard> guard_;
};

/// `--case K`: one case in this process (what each job of a parallel sweep runs). Exit 0 done,
/// 1 failed, 130 interrupted; the summary is left to the sweep that runs them all.
int sweep_one_case(const pipeline::SweepPlan& plan, const pipeline::SweepOptions& so, std::size_t index)
{
    if (index > plan.cases.size())
        throw InputError("--case " + std::to_string(index) + ": " + plan.path + " has cases 1 to " +
                         std::to_string(plan.cases.size()));
    pipeline::prepare_sweep_folder(plan);
    const pipeline::SweepCase& c = plan.cases[index - 1];
    SweepProgress progress;
    progress.case_started(c, 0, plan.cases.size());
    const auto t0 = std::chrono::steady_clock::now();
    std::string why;
    const pipeline::CaseOutcome out = pipeline::run_sweep_case(plan, index - 1, so, progress, &why);
    if (out == pipeline::CaseOutcome::Interrupted) {
        log_warn("sweep: " + c.name + " interrupted; it is in its checkpoint");
        return 130;
    }
    const bool done = out == pipeline::CaseOutcome::Done;
    progress.case_ended(c, done ? "done" : "failed", why,
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return done ? 0 : 1;
}

/// The closing lines (or JSON) of a sweep, and its exit code.
int report_sweep(const SweepOptions& o, const std::string& out, const pipeline::SweepResult& r)
{
    if (r.interrupted) {
        log_warn("sweep: interrupted; the cases in flight are in their checkpoints: continue with `cratersim sweep " +
                 o.sweep_path + " --out " + out + "`");
        return 130;
    }
    Report report;
    report.add("sweep_file", o.sweep_path);
    report.add("out_dir", out);
    report.add("summary", r.summary_path);
    report.add("cases", static_cast<std::int64_t>(r.total));
    report.add("done", static_cast<std::int64_t>(r.done));
    report.add("failed", static_cast<std::int64_t>(r.failed));
    report.add("ran", static_cast<std::int64_t>(r.ran));
    report.add("lost", static_cast<std::int64_t>(r.lost));
    report.add("jobs", static_cast<std::int64_t>(r.jobs));
    if (o.json) {
        std::fputs(report.to_json().c_str(), stdout);
    } else {
        std::printf("summary:    %s\n", r.summary_path.c_str());
        std::printf("cases:      %zu: %zu done, %zu failed (%zu run now, the rest were complete)\n", r.total, r.done,
                    r.failed, r.ran);
        if (r.lost) std::printf("lost:       %zu (their processes died; they run again next time)\n", r.lost);
    }
    return r.failed > 0 || r.lost > 0 ? 1 : 0;
}

/// `--plan`: the cases, their beds and the work they ask for, without running or writing anything.
int print_plan(const SweepOptions& o, const pipeline::SweepPlan& plan)
{
    std::set<std::string> beds;
    double grain_steps = 0.0, grains_max = 0.0, live_max = 0.0;
    bool any_held = false;
    Report report;
    std::vector<std::string> lines;
    for (const pipeline::SweepCase& c : plan.cases) {
        const SceneDerived d = derive(c.scene);
        const double steps = c.scene.run.end_time_s / c.scene.run.dt_s;
        // A held far bed's grains never wake (run.hold_far_bed): the work is the live region's.
        const bool held = holds_far_bed(c.scene);
        const double live = live_grain_estimate(c.scene);
        any_held = any_held || held;
        grain_steps += live * steps;
        grains_max = std::max(grains_max, d.expected_grain_count);
        live_max = std::max(live_max, live);
        char live_note[160] = "";
        if (held) {
            const LiveRegion z = live_region(c.scene);
            std::snprintf(live_note, sizeof live_note, " (live %.3f m x %.3f m, ~%.0f grains)", z.diameter_m,
                          z.height_m, live);
        }
        std::string bed = std::to_string(c.scene.run.seed);
        try {
            bed = pipeline::bed_cache_file(c.scene,
                                           o.cache_dir.empty() ? pipeline::default_bed_cache_dir() : o.cache_dir);
        } catch (const InputError&) {
        }
        beds.insert(bed);
        const std::string past_wall = container_fit_warning(c.scene, o.sweep_path);
        if (!past_wall.empty()) log_warn("sweep: " + c.name + ": " + past_wall);
        char line[512];
        std::snprintf(line, sizeof line, "%s  %-48s bed %.3f m x %.3f m, ~%.0f grains%s, %.0f steps%s%s",
                      c.name.c_str(), c.label().c_str(), c.scene.bed.diameter_m, c.scene.bed.height_m,
                      d.expected_grain_count, live_note, steps, std::filesystem::exists(bed) ? " (bed cached)" : "",
                      past_wall.empty() ? "" : " (the crater would reach the wall)");
        lines.emplace_back(line);
    }
    report.add("sweep_file", o.sweep_path);
    report.add("cases", static_cast<std::int64_t>(plan.cases.size()));
    report.add("distinct_beds", static_cast<std::int64_t>(beds.size()));
    report.add("grains_max", grains_max);
    report.add("live_grains_max", live_max);
    report.add("grain_steps_upper_bound", grain_steps);
    if (o.json) {
        std::fputs(report.to_json().c_str(), stdout);
        return 0;
    }
    for (const std::string& l : lines) std::printf("%s\n", l.c_str());
    std::printf("cases:        %zu, %zu distinct beds, up to ~%.0f grains", plan.cases.size(), beds.size(), grains_max);
    if (any_held) std::printf(" (~%.0f in a live region: the far bed held, run.hold_far_bed)", live_max);
    std::printf("\n");
    std::printf(
        "grain-steps:  %.3g at most (every grain %severy step to run.end_time_s; a run ends at rest "
        "before that, and sleeping grains cost little): divide by the rate of `cratersim bench` for an "
        "upper bound of the wall time\n",
        grain_steps, any_held ? "of the live regions " : "");
    return 0;
}

/// Under mpirun: rank 0 hands out the cases and reports; the others run them.
int sweep_mpi(const SweepOptions& o, const pipeline::SweepPlan& plan, const pipeline::SweepOptions& so,
              const std::string& out)
{
    if (o.jobs > 1) throw InputError("--jobs: under mpirun the ranks run the cases; give -np instead of --jobs");
    RankProgress worker;
    SweepProgress coordinator;
    std::optional<InterruptGuard> guard;
    guard.emplace();  // rank 0: a signal any time stops handing out cases
    const pipeline::MpiSweepResult m = pipeline::run_sweep_mpi(plan, so, coordinator, worker);
    if (m.rank != 0) return 0;
    if (m.size > 1) log_info("sweep: " + std::to_string(m.size - 1) + " ranks ran the cases");
    return report_sweep(o, out, m.sweep);
}

int sweep(const SweepOptions& o)
{
    const std::string out = o.out.empty() ? std::filesystem::path(o.sweep_path).stem().string() : o.out;
    const pipeline::SweepPlan plan = pipeline::load_sweep(o.sweep_path, out);
    log_info("sweep: " + o.sweep_path + ": " + std::to_string(plan.cases.size()) + " cases into " + out);
    pipeline::SweepOptions so;
    so.cache_dir = o.cache_dir;
    so.threads = o.threads;
    so.render = o.render;
    so.jobs = o.jobs;
    if (o.plan_only) return print_plan(o, plan);
    if (o.summary_only) {
        const std::string path = pipeline::write_sweep_summary(plan);
        std::printf("summary:    %s\n", path.c_str());
        return 0;
    }
    if (o.only_case) return sweep_one_case(plan, so, o.only_case);
    if (pipeline::started_by_mpi_launcher()) return sweep_mpi(o, plan, so, out);
    return report_sweep(o, out, run_sweep_with_progress(plan, so, "sweep"));
}

}  // namespace

void add_sweep_command(CLI::App& cli, Registry& registry)
{
    auto o = std::make_shared<SweepOptions>();
    CLI::App* sub = cli.add_subcommand(
        "sweep",
        "Many impacts from one sweep file (a base scene and the keys to vary, as axes or a case table): "
        "each case's run file, resumable, cases side by side (--jobs) or across nodes (under mpirun), and a "
        "summary (CSV and HDF5) with one row per case");
    sub->add_option("sweep", o->sweep_path, "Sweep file (TOML)")->required()->check(readable_file());
    sub->add_option("--out", o->out, "Folder for the cases, runs and summary (default: the sweep file's name, here)");
    sub->add_option("--cache-dir", o->cache_dir,
                    "Bed cache folder (default: $CRATERSIM_BED_CACHE, else ~/.cache/cratersim/beds)");
    sub->add_option("--threads", o->threads, "OpenMP threads per case (0: all); results do not depend on it")
        ->check(CLI::Range(0, 1024));
    sub->add_option("--jobs", o->jobs,
                    "Cases at once, each in its own process (its output in DIR/runs/case-NNNN.log); default: "
                    "one per core (cores / --threads), which here beats threads per case")
        ->check(CLI::Range(1, 1024));
    sub->add_option("--case", o->only_case,
                    "Run only case K (from 1) in this process, as each job does; the summary is not written")
        ->check(CLI::Range(1, 100000));
    sub->add_flag("--plan", o->plan_only,
                  "List the cases, their beds and grain counts and the work they ask for; run nothing, write nothing");
    sub->add_flag("--summary", o->summary_only,
                  "Only write DIR/summary.csv and summary.h5 from the run files in DIR (e.g. copied back from a "
                  "cluster, or while cases run elsewhere); run nothing");
    sub->add_flag("--render", o->render, "Render each case's standard views (PNG) beside its run file");
    sub->add_flag("--json", o->json, "Print the closing summary as one JSON object on stdout");
    registry.push_back({sub, [o] { return sweep(*o); }});
}

}  // namespace cratersim::app
