// SPDX-License-Identifier: MIT
// Checks of command-line values shared by the subcommands (CLI11 validators): every number a flag
// supplies is finite and inside a stated range, every input file is a readable regular file. A
// failed check is one line `--flag: value: reason (allowed ...)`, exit 2, before any work.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

#include <CLI/CLI.hpp>

#include "core/format.h"
#include "core/input_file.h"

namespace cratersim::app {

/// A finite number in [lo, hi] (`unit` is said in the message, e.g. "m").
inline CLI::Validator finite_in(double lo, double hi, const std::string& unit)
{
    const std::string allowed =
        "allowed [" + format_number(lo) + ", " + format_number(hi) + "]" + (unit.empty() ? std::string() : " " + unit);
    return CLI::Validator(
        [lo, hi, allowed](std::string& text) -> std::string {
            char* end = nullptr;
            errno = 0;
            const double v = std::strtod(text.c_str(), &end);
            if (text.empty() || end == text.c_str() || *end != '\0') return text + ": not a number (" + allowed + ")";
            if (!std::isfinite(v) || errno == ERANGE) return text + ": not a finite number (" + allowed + ")";
            if (v < lo || v > hi) return text + ": out of range (" + allowed + ")";
            return "";
        },
        allowed, "FINITE");
}

/// `--grain-diameter` of a map: a diameter in [1e-9, 100] m, `auto` (read from the map's caps,
/// morphology::estimate_grain_scale) or `none` (a terrain: thresholds from its roughness).
inline CLI::Validator grain_diameter_choice()
{
    const CLI::Validator number = finite_in(1e-9, 100.0, "m");
    return CLI::Validator(
        [number](std::string& text) -> std::string {
            if (text == "auto" || text == "none") return "";
            std::string t = text;
            const std::string why = number(t);
            return why.empty() ? why : why.substr(0, why.size() - 1) + ", or auto, or none)";
        },
        "D in [1e-09, 100] m, auto or none", "GRAIN_D");
}

/// The diameter a checked `--grain-diameter` gives, m; 0 for `auto` and `none`.
inline double grain_diameter_value(const std::string& text)
{
    return text == "auto" || text == "none" ? 0.0 : std::strtod(text.c_str(), nullptr);
}

/// A finite number > 0 and <= hi.
inline CLI::Validator positive_up_to(double hi, const std::string& unit)
{
    const std::string allowed = "allowed (0, " + format_number(hi) + "]" + (unit.empty() ? std::string() : " " + unit);
    return CLI::Validator(
        [hi, allowed](std::string& text) -> std::string {
            char* end = nullptr;
            errno = 0;
            const double v = std::strtod(text.c_str(), &end);
            if (text.empty() || end == text.c_str() || *end != '\0') return text + ": not a number (" + allowed + ")";
            if (!std::isfinite(v)) return text + ": not a finite number (" + allowed + ")";
            if (!(v > 0.0) || v > hi) return text + ": out of range (" + allowed + ")";
            return "";
        },
        allowed, "POSITIVE");
}

/// An existing, readable regular file (not a folder, a device, a dangling link or a loop).
inline CLI::Validator readable_file()
{
    return CLI::Validator(
        [](std::string& path) -> std::string {
            const std::string reason = unreadable_reason(path);
            return reason.empty() ? std::string() : path + ": " + reason;
        },
        "FILE", "READABLE_FILE");
}

}  // namespace cratersim::app
