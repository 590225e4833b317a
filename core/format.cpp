// SPDX-License-Identifier: MIT
// Round-trip number formatting with std::to_chars.
#include "core/format.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace cratersim {

std::string format_number(double v)
{
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, res.ptr);
}

std::string format_sig(double v, int digits)
{
    if (!std::isfinite(v)) return format_number(v);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    return buf;
}

}  // namespace cratersim
