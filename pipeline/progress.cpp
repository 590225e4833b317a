// SPDX-License-Identifier: MIT
#include "pipeline/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include "core/format.h"
#include "core/log.h"

namespace cratersim::pipeline {

StderrProgress::StderrProgress()
    : tty_(isatty(STDERR_FILENO) != 0), t0_(Clock::now()), last_bed_line_(Clock::now() - std::chrono::hours(1))
{
}

StderrProgress::~StderrProgress() { finish_line(); }

void StderrProgress::bed_progress(const sim::BedProgress& p)
{
    if (Clock::now() - last_bed_line_ < std::chrono::seconds(5)) return;
    last_bed_line_ = Clock::now();
    char b[200];
    std::snprintf(b, sizeof b, "bed: %-16s t = %.3f s  settled %zu/%zu grains", p.phase.c_str(), p.time_s,
                  p.grains_settled, p.grains);
    log_info(b);
}

void StderrProgress::bed_ready(const CachedBed& bed)
{
    log_info("run: bed " + bed.path + (bed.cached ? " (cached)" : " (prepared)") + ": " +
             std::to_string(bed.bed.size()) + " grains, phi = " + format_sig(bed.measurement.phi, 4));
}

void StderrProgress::impact_started(const sim::ImpactRun& run, bool /*resumed*/)
{
    t0_ = Clock::now();
    last_ = 0.0;
    steps0_ = static_cast<double>(run.status().steps);
    update(run, true);
}

void StderrProgress::impact_finished(const sim::ImpactRun& run)
{
    update(run, true);
    finish_line();
}

void StderrProgress::checkpoint_written(const std::string& path, double simulated_time_s)
{
    log_debug("run: checkpoint " + path + " at t = " + format_sig(simulated_time_s, 6) + " s");
}

void StderrProgress::update(const sim::ImpactRun& run, bool force)
{
    const double now = std::chrono::duration<double>(Clock::now() - t0_).count();
    if (!force && now - last_ < (tty_ ? 0.5 : 10.0)) return;
    if (log_level() < LogLevel::Info) return;
    const auto steps = static_cast<double>(run.status().steps);
    if (now > last_) rate_ = (steps - steps0_) / (now - last_);
    last_ = now;
    steps0_ = steps;
    const std::string line = progress_line(run, rate_, log_level() >= LogLevel::Debug);
    if (tty_) {
        std::fprintf(stderr, "\r%-150s", line.c_str());
        std::fflush(stderr);
        dirty_line_ = true;
    } else {
        std::fprintf(stderr, "%s\n", line.c_str());
    }
}

void StderrProgress::finish_line()
{
    if (dirty_line_) std::fputc('\n', stderr);
    dirty_line_ = false;
}

}  // namespace cratersim::pipeline
