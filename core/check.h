// SPDX-License-Identifier: MIT
// Invariant checks in two tiers, as pbrt-v4 has them: CRATERSIM_CHECK(condition, message) always,
// CRATERSIM_DCHECK(condition, message) only in builds without NDEBUG (the Debug and sanitizer
// builds), for checks too costly for the inner loops of a release build. A failed check is a bug
// in this program, not bad input: it throws LogicError naming the file, the line, the condition
// and the message, and the command exits 1 ("internal error"), never 2. Bad input is refused with
// InputError instead (exit 2), where it enters: the scene validator, the file readers, the flags.
#pragma once

#include <string>

#include "core/errors.h"

namespace cratersim::detail {

[[noreturn]] inline void check_failed(const char* file, int line, const char* condition, const std::string& message)
{
    throw LogicError(std::string(file) + ":" + std::to_string(line) + ": check failed: " + condition +
                     (message.empty() ? std::string() : ": " + message));
}

}  // namespace cratersim::detail

#define CRATERSIM_CHECK(condition, message)                                                             \
    do {                                                                                                \
        if (!(condition)) ::cratersim::detail::check_failed(__FILE__, __LINE__, #condition, (message)); \
    } while (false)

#ifdef NDEBUG
// Not evaluated (but still compiled, so that it cannot rot).
#define CRATERSIM_DCHECK(condition, message)        \
    do {                                            \
        if (false && !(condition)) (void)(message); \
    } while (false)
#else
#define CRATERSIM_DCHECK(condition, message) CRATERSIM_CHECK(condition, message)
#endif
