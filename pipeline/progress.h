// SPDX-License-Identifier: MIT
// A JobObserver that shows a job's progress on stderr through the log: bed lines every 5 s, then
// the impact's progress line (pipeline::progress_line), rewritten in place every 0.5 s on a
// terminal, a new line every 10 s otherwise (a log file). Nothing below LogLevel::Info.
#pragma once

#include <chrono>

#include "pipeline/impact_job.h"

namespace cratersim::pipeline {

class StderrProgress : public JobObserver {
public:
    StderrProgress();
    ~StderrProgress() override;
    StderrProgress(const StderrProgress&) = delete;
    StderrProgress& operator=(const StderrProgress&) = delete;

    void bed_progress(const sim::BedProgress& p) override;
    void bed_ready(const CachedBed& bed) override;
    void impact_started(const sim::ImpactRun& run, bool resumed) override;
    void impact_advanced(const sim::ImpactRun& run) override { update(run, false); }
    void impact_finished(const sim::ImpactRun& run) override;
    void checkpoint_written(const std::string& path, double simulated_time_s) override;

protected:
    /// Ends a progress line left open on a terminal (before other output).
    void finish_line();

private:
    using Clock = std::chrono::steady_clock;
    void update(const sim::ImpactRun& run, bool force);

    bool tty_;
    Clock::time_point t0_, last_bed_line_;
    double last_ = 0.0, steps0_ = 0.0, rate_ = 0.0;
    bool dirty_line_ = false;
};

}  // namespace cratersim::pipeline
