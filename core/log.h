// SPDX-License-Identifier: MIT
// One leveled logger for the whole toolkit. Writes to stderr, never to stdout (stdout carries
// results and --json output).
#pragma once

#include <string_view>

namespace cratersim {

enum class LogLevel { Error = 0, Warn = 1, Info = 2, Debug = 3 };

/// Messages above `level` are dropped. Default: Info.
void set_log_level(LogLevel level);
LogLevel log_level();

void log(LogLevel level, std::string_view message);
inline void log_error(std::string_view m) { log(LogLevel::Error, m); }
inline void log_warn(std::string_view m) { log(LogLevel::Warn, m); }
inline void log_info(std::string_view m) { log(LogLevel::Info, m); }
inline void log_debug(std::string_view m) { log(LogLevel::Debug, m); }

}  // namespace cratersim
