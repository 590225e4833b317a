// SPDX-License-Identifier: MIT
// Formatting of diagnostics and input errors.
#include "core/errors.h"

namespace cratersim {

std::string Diagnostic::to_string() const
{
    std::string out;
    if (!file.empty()) {
        out += file;
        if (line > 0) out += ":" + std::to_string(line);
        out += ": ";
    }
    if (!key.empty()) out += key + ": ";
    out += message;
    return out;
}

namespace {
std::string join(const std::vector<Diagnostic>& diagnostics)
{
    std::string out;
    for (const auto& d : diagnostics) {
        if (!out.empty()) out += '\n';
        out += d.to_string();
    }
    return out;
}
}  // namespace

InputError::InputError(const std::string& message) : std::invalid_argument(message)
{
    diagnostics_.push_back(Diagnostic{"", 0, "", message});
}

InputError::InputError(std::vector<Diagnostic> diagnostics)
    : std::invalid_argument(join(diagnostics)), diagnostics_(std::move(diagnostics))
{
}

}  // namespace cratersim
