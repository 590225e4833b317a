// SPDX-License-Identifier: MIT
// SIGINT and SIGTERM turned into a request to stop (a long job then checkpoints and returns),
// for as long as an InterruptGuard lives; the previous handlers come back on its destruction.
// InterruptibleProgress: a job's progress on stderr that stops it that way (run and sweep).
#pragma once

#include <csignal>
#include <optional>

#include "pipeline/progress.h"

namespace cratersim::app {

class InterruptGuard {
public:
    InterruptGuard();
    ~InterruptGuard();
    InterruptGuard(const InterruptGuard&) = delete;
    InterruptGuard& operator=(const InterruptGuard&) = delete;
    /// A SIGINT or SIGTERM came since the guard was made.
    static bool requested();

private:
    void (*old_int_)(int) = SIG_DFL;
    void (*old_term_)(int) = SIG_DFL;
};

/// The progress on stderr, and SIGINT/SIGTERM while the impact steps turned into a stop with a
/// checkpoint (before, during the bed's preparation, they end the program as usual).
class InterruptibleProgress final : public pipeline::StderrProgress {
public:
    void impact_started(const sim::ImpactRun& run, bool resumed) override
    {
        guard_.emplace();  // before the first progress line: a test waits for it to signal
        StderrProgress::impact_started(run, resumed);
    }
    void impact_finished(const sim::ImpactRun& run) override
    {
        StderrProgress::impact_finished(run);
        guard_.reset();
    }
    bool stop_requested() override
    {
        if (!guard_ || !InterruptGuard::requested()) return false;
        finish_line();
        return true;
    }

private:
    std::optional<InterruptGuard> guard_;
};

}  // namespace cratersim::app
