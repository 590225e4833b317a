// SPDX-License-Identifier: MIT
// SIGINT and SIGTERM turned into a request to stop (a long job then checkpoints and returns),
// for as long as an InterruptGuard lives; the previous handlers come back on its destruction.
#pragma once

#include <csignal>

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

}  // namespace cratersim::app
