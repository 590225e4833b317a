// SPDX-License-Identifier: MIT
#include "app/interrupt.h"

namespace cratersim::app {

namespace {
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_interrupt(int) { g_interrupted = 1; }
}  // namespace

InterruptGuard::InterruptGuard()
{
    g_interrupted = 0;
    old_int_ = std::signal(SIGINT, on_interrupt);
    old_term_ = std::signal(SIGTERM, on_interrupt);
}

InterruptGuard::~InterruptGuard()
{
    std::signal(SIGINT, old_int_);
    std::signal(SIGTERM, old_term_);
}

bool InterruptGuard::requested() { return g_interrupted != 0; }

}  // namespace cratersim::app
