// SPDX-License-Identifier: MIT
// The exception family of cratersim. Libraries throw; only app/ turns these into exit codes.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace cratersim {

/// One problem found in an input file, printed as one line: `file:line: key = value: message`.
struct Diagnostic {
    std::string file;  ///< input file the value came from (empty if none)
    int line = 0;  ///< 1-based line of the value, 0 when unknown
    std::string key;  ///< dotted key path, e.g. `impact.alpha_deg`
    std::string message;  ///< what is wrong and what is allowed

    std::string to_string() const;
};

/// Bad input (scene file, command-line value, external data): exit code 2, nothing written.
class InputError : public std::invalid_argument {
public:
    explicit InputError(const std::string& message);
    explicit InputError(std::vector<Diagnostic> diagnostics);
    const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

private:
    std::vector<Diagnostic> diagnostics_;
};

/// A file that cannot be read or written (missing, truncated, corrupt, unknown schema).
class IoError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// A simulation that went numerically wrong (NaN, overlap blow-up, energy growth).
class NumericalError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// Off-screen rendering failed (no OpenGL context, a GL error, a shader that does not compile).
class RenderError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// A broken invariant of the program's own logic (a bug, never bad input): thrown by
/// CRATERSIM_CHECK / CRATERSIM_DCHECK (core/check.h); the command exits 1 ("internal error").
class LogicError : public std::logic_error {
public:
    using std::logic_error::logic_error;
};

}  // namespace cratersim
