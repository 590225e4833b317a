// SPDX-License-Identifier: MIT
// Look-up in the embedded datasets table.
#include "core/embedded.h"

namespace cratersim {

const EmbeddedFile* find_embedded(std::string_view path)
{
    for (const auto& file : embedded_files())
        if (file.path == path) return &file;
    return nullptr;
}

}  // namespace cratersim
