// SPDX-License-Identifier: MIT
// Number formatting shared by messages, TOML and JSON output.
#pragma once

#include <string>

namespace cratersim {

/// Shortest decimal text that reads back to exactly `v` ("0.1", "2e-06", "1e+300"); "nan", "inf".
std::string format_number(double v);

/// `v` with `digits` significant digits, for human-readable summaries.
std::string format_sig(double v, int digits = 4);

}  // namespace cratersim
