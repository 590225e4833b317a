// SPDX-License-Identifier: MIT
// printf-style formatting into a std::string of the needed size (messages of the morphology module).
#pragma once

#include <cstdarg>
#include <cstdio>
#include <string>

namespace cratersim::morphology::detail {

#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
inline std::string
sformat(const char* fmt, ...)
{
    va_list args;
    va_start(args, fmt);
    va_list copy;
    va_copy(copy, args);
    const int n = std::vsnprintf(nullptr, 0, fmt, copy);
    va_end(copy);
    std::string out(n > 0 ? static_cast<std::size_t>(n) : 0, '\0');
    if (n > 0) std::vsnprintf(out.data(), out.size() + 1, fmt, args);
    va_end(args);
    return out;
}

}  // namespace cratersim::morphology::detail
