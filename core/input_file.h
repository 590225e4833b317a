// SPDX-License-Identifier: MIT
// Input files read whole (scene files, includes, checkpoints, small images): why a path cannot be
// read, in words a user understands, and bounded reads of regular files only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace cratersim {

/// Largest scene file (or include) read, bytes: real scenes are a few kB.
inline constexpr std::uintmax_t kMaxSceneFileBytes = 16u << 20;

/// Why `path` cannot be read as an input file, or "" when it can: "no such file", "a symbolic
/// link loop (too many levels of symbolic links)", "is a folder, not a file", "not a regular file
/// (a device, pipe or socket)", "permission denied", or the system's reason.
std::string unreadable_reason(const std::string& path);

/// Size of the regular file at `path`, bytes.
/// \throws InputError `path: reason` (see unreadable_reason).
std::uintmax_t input_file_size(const std::string& path);

/// Reads the regular file at `path` whole, refusing anything larger than `max_bytes` before
/// reading it. `what` names the kind of file in messages ("scene file").
/// \throws InputError `path: reason` for a file that cannot be read (unreadable_reason) or is too
///         large (naming its size and the limit).
std::string read_input_file(const std::string& path, std::uintmax_t max_bytes, const std::string& what);

}  // namespace cratersim
