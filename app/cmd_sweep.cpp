// SPDX-License-Identifier: MIT
// `cratersim sweep SWEEP.toml [--out DIR]`: many impacts from one file (pipeline/sweep.h), with a
// line per case (done / total, failures, wall time, time left), each case's progress line, and
// SIGINT/SIGTERM turned into a checkpoint of the case in flight.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "app/command.h"
#include "app/interrupt.h"
#include "app/validators.h"
#include "core/format.h"
#include "core/log.h"
#include "core/report.h"
#include "io/checkpoint.h"
#include "pipeline/sweep.h"

namespace cratersim::app {

namespace {

struct SweepOptions {
    std::string sweep_path;
    std::string out;  // empty: ./<sweep file's stem>
    std::string cache_dir;  // empty: default_bed_cache_dir()
    int threads = -1;
    bool render = false;
    bool json = false;
};

/// Forwards each case's job to an InterruptibleProgress (its progress line; SIGINT or SIGTERM while
/// it steps stops the sweep with a checkpoint), and prints a line per case.
class SweepProgress final : public pipeline::SweepObserver {
public:
    void case_started(const pipeline::SweepCase& c, std::size_t done, std::size_t total) override
    {
        total_ = total;
        done_before_ = done;
        log_info("sweep: " + c.name + " (" + std::to_string(c.index) + "/" + std::to_string(total) + "): " + c.label() +
                 (std::filesystem::exists(io::checkpoint_path(c.run_path)) ? " (resuming)" : ""));
        job_.emplace();
    }
    void case_ended(const pipeline::SweepCase& c, const std::string& status, const std::string& why,
                    double wall_s) override
    {
        job_.reset();
        ++ran_;
        ran_wall_s_ += wall_s;
        if (status == "failed") ++failed_;
        const std::size_t done = done_before_ + 1, left = total_ - done;
        const double mean = ran_wall_s_ / static_cast<double>(ran_);
        log_info("sweep: " + c.name + " " + status + (why.empty() ? "" : ": " + why) + " in " +
                 pipeline::clock_text(wall_s) + "; " + std::to_string(done) + "/" + std::to_string(total_) +
                 " finished, " + std::to_string(failed_) + " failed here, wall " + pipeline::clock_text(since_start()) +
                 ", left ~ " + pipeline::clock_text(mean * static_cast<double>(left)) +
                 " (at this call's mean case time)");
    }
    void bed_progress(const sim::BedProgress& p) override { job_->bed_progress(p); }
    void bed_ready(const pipeline::CachedBed& bed) override { job_->bed_ready(bed); }
    void impact_started(const sim::ImpactRun& run, bool resumed) override { job_->impact_started(run, resumed); }
    void impact_advanced(const sim::ImpactRun& run) override { job_->impact_advanced(run); }
    void impact_finished(const sim::ImpactRun& run) override { job_->impact_finished(run); }
    void checkpoint_written(const std::string& path, double t) override { job_->checkpoint_written(path, t); }
    bool stop_requested() override { return job_->stop_requested(); }

private:
    double since_start() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

    std::optional<InterruptibleProgress> job_;
    std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
    std::size_t total_ = 0, done_before_ = 0, ran_ = 0, failed_ = 0;
    double ran_wall_s_ = 0.0;
};

int sweep(const SweepOptions& o)
{
    const std::string out = o.out.empty() ? std::filesystem::path(o.sweep_path).stem().string() : o.out;
    const pipeline::SweepPlan plan = pipeline::load_sweep(o.sweep_path, out);
    log_info("sweep: " + o.sweep_path + ": " + std::to_string(plan.cases.size()) + " cases into " + out);
    pipeline::SweepOptions so;
    so.cache_dir = o.cache_dir;
    so.threads = o.threads;
    so.render = o.render;
    SweepProgress progress;
    const pipeline::SweepResult r = pipeline::run_sweep(plan, so, progress);
    if (r.interrupted) {
        log_warn("sweep: interrupted; the case in flight is in its checkpoint: continue with `cratersim sweep " +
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
    if (o.json) {
        std::fputs(report.to_json().c_str(), stdout);
    } else {
        std::printf("summary:    %s\n", r.summary_path.c_str());
        std::printf("cases:      %zu: %zu done, %zu failed (%zu run now, the rest were complete)\n", r.total, r.done,
                    r.failed, r.ran);
    }
    return r.failed > 0 ? 1 : 0;
}

}  // namespace

void add_sweep_command(CLI::App& cli, Registry& registry)
{
    auto o = std::make_shared<SweepOptions>();
    CLI::App* sub = cli.add_subcommand(
        "sweep",
        "Many impacts from one sweep file (a base scene and the keys to vary, as axes or a case table): "
        "each case's run file, resumable, and a summary CSV with one row per case");
    sub->add_option("sweep", o->sweep_path, "Sweep file (TOML)")->required()->check(readable_file());
    sub->add_option("--out", o->out, "Folder for the cases, runs and summary (default: the sweep file's name, here)");
    sub->add_option("--cache-dir", o->cache_dir,
                    "Bed cache folder (default: $CRATERSIM_BED_CACHE, else ~/.cache/cratersim/beds)");
    sub->add_option("--threads", o->threads, "OpenMP threads per case (0: all); results do not depend on it")
        ->check(CLI::Range(0, 1024));
    sub->add_flag("--render", o->render, "Render each case's standard views (PNG) beside its run file");
    sub->add_flag("--json", o->json, "Print the closing summary as one JSON object on stdout");
    registry.push_back({sub, [o] { return sweep(*o); }});
}

}  // namespace cratersim::app
