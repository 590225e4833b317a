// SPDX-License-Identifier: MIT
// One function per subcommand. Each returns the process exit code (0 success, 1 failure,
// 2 bad input) or throws a cratersim exception that main() maps to one.
#pragma once

#include <string>

namespace cratersim::app {

/// `cratersim check [SCENE]`: resolve and validate a scene (default: the embedded one).
int check(const std::string& scene_path, bool json);

}  // namespace cratersim::app
