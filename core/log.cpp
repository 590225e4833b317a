// SPDX-License-Identifier: MIT
// Leveled logging to stderr; one line per message, prefixed with the level.
#include "core/log.h"

#include <atomic>
#include <cstdio>
#include <mutex>

namespace cratersim {

namespace {
std::atomic<int> g_level{static_cast<int>(LogLevel::Info)};
std::mutex g_mutex;
constexpr const char* kPrefix[] = {"error", "warning", "info", "debug"};
}  // namespace

void set_log_level(LogLevel level) { g_level.store(static_cast<int>(level)); }
LogLevel log_level() { return static_cast<LogLevel>(g_level.load()); }

void log(LogLevel level, std::string_view message)
{
    if (static_cast<int>(level) > g_level.load()) return;
    std::lock_guard<std::mutex> lock(g_mutex);
    std::fprintf(stderr, "cratersim: %s: %.*s\n", kPrefix[static_cast<int>(level)], static_cast<int>(message.size()),
                 message.data());
}

}  // namespace cratersim
