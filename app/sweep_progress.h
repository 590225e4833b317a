// SPDX-License-Identifier: MIT
// The progress of a sweep on stderr (a line per case: done / total, failures, wall time, time
// left; each case's progress line), shared by `cratersim sweep` and `cratersim study`.
#pragma once

#include <chrono>
#include <optional>
#include <string>

#include "app/interrupt.h"
#include "core/log.h"
#include "pipeline/sweep.h"

namespace cratersim::app {

/// Forwards each case's job to an InterruptibleProgress (its progress line; SIGINT or SIGTERM while
/// it steps stops the sweep with a checkpoint), and prints a line per case.
class SweepProgress final : public pipeline::SweepObserver {
public:
    explicit SweepProgress(int jobs = 1) : jobs_(jobs) {}
    void case_started(const pipeline::SweepCase& c, std::size_t done, std::size_t total) override
    {
        total_ = total;
        if (!started_) finished_ = done;
        started_ = true;
        log_info("sweep: " + c.name + " (" + std::to_string(c.index) + "/" + std::to_string(total) + "): " + c.label());
        if (jobs_ == 1) job_.emplace();
    }
    void case_ended(const pipeline::SweepCase& c, const std::string& status, const std::string& why,
                    double wall_s) override
    {
        job_.reset();
        const bool finished = status == "done" || status == "failed";
        if (finished) {
            ++ran_;
            ran_wall_s_ += wall_s;
            ++finished_;
        }
        if (status == "failed") ++failed_;
        const std::size_t left = total_ - finished_;
        const double mean = ran_ ? ran_wall_s_ / static_cast<double>(ran_) : 0.0;
        log_info("sweep: " + c.name + " " + status + (why.empty() ? "" : ": " + why) + " in " +
                 pipeline::clock_text(wall_s) + "; " + std::to_string(finished_) + "/" + std::to_string(total_) +
                 " finished, " + std::to_string(failed_) + " failed here, wall " + pipeline::clock_text(since_start()) +
                 (ran_ ? ", left ~ " + pipeline::clock_text(mean * static_cast<double>(left) / jobs_) +
                             " (at this call's mean case time" +
                             (jobs_ > 1 ? ", " + std::to_string(jobs_) + " at once" : "") + ")"
                       : ""));
    }
    void bed_progress(const sim::BedProgress& p) override { job_->bed_progress(p); }
    void bed_ready(const pipeline::CachedBed& bed) override { job_->bed_ready(bed); }
    void impact_started(const sim::ImpactRun& run, bool resumed) override { job_->impact_started(run, resumed); }
    void impact_advanced(const sim::ImpactRun& run) override { job_->impact_advanced(run); }
    void impact_finished(const sim::ImpactRun& run) override { job_->impact_finished(run); }
    void checkpoint_written(const std::string& path, double t) override { job_->checkpoint_written(path, t); }
    /// One case in this process: SIGINT/SIGTERM while it steps. Jobs in child processes: a signal
    /// any time (the guard lives as long as the sweep; the children checkpoint their cases).
    bool stop_requested() override { return job_ ? job_->stop_requested() : InterruptGuard::requested(); }

private:
    double since_start() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

    int jobs_;
    std::optional<InterruptibleProgress> job_;
    std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
    std::size_t total_ = 0, finished_ = 0, ran_ = 0, failed_ = 0;
    bool started_ = false;
    double ran_wall_s_ = 0.0;
};

/// Runs the plan's pending cases in this process or its jobs, as `cratersim sweep` and `study` do:
/// the job count chosen (pipeline::resolve_jobs) and said under `who`, a line per case, and with
/// jobs a SIGINT/SIGTERM at any time checkpointing the cases in flight.
inline pipeline::SweepResult run_sweep_with_progress(const pipeline::SweepPlan& plan,
                                                     const pipeline::SweepOptions& options, const std::string& who)
{
    const pipeline::SweepOptions chosen = pipeline::resolve_jobs(options, pipeline::pending_cases(plan).size());
    if (chosen.jobs > 1)
        log_info(who + ": " + std::to_string(chosen.jobs) + " cases at once, " + std::to_string(chosen.threads) +
                 " thread(s) each (--jobs, --threads)");
    SweepProgress progress(chosen.jobs);
    std::optional<InterruptGuard> guard;
    if (chosen.jobs > 1) guard.emplace();
    return pipeline::run_sweep(plan, chosen, progress);
}

}  // namespace cratersim::app
