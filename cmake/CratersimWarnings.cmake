# SPDX-License-Identifier: MIT
# Compiler flags shared by every cratersim target: warnings, optimisation, sanitizers.
add_library(cratersim_flags INTERFACE)
add_library(cratersim::flags ALIAS cratersim_flags)
target_compile_options(cratersim_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  $<$<CONFIG:Release>:-O3>
  # GCC 12 reports false -Wrestrict positives inside std::string concatenation (GCC PR 105329).
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
# Release stays portable (no -march=native): the binary is run on other machines of the same kind.

if(CRATERSIM_SANITIZE)
  target_compile_options(cratersim_flags INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(cratersim_flags INTERFACE -fsanitize=address,undefined)
endif()
