// SPDX-License-Identifier: MIT
// Text files from datasets/ compiled into the binary (default scene, the paper's defaults).
#pragma once

#include <string_view>
#include <vector>

namespace cratersim {

struct EmbeddedFile {
    std::string_view path;  ///< path relative to datasets/, e.g. `scenes/default.toml`
    std::string_view text;
};

/// Every embedded file, in the order CMake listed them.
const std::vector<EmbeddedFile>& embedded_files();

/// The embedded file at `path` (relative to datasets/), or nullptr.
const EmbeddedFile* find_embedded(std::string_view path);

}  // namespace cratersim
