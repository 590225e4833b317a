# SPDX-License-Identifier: MIT
# Writes OUT, a C++ source that defines cratersim::kGitHash, from the commit the source tree SRC is
# at ("-dirty" when tracked files differ from it; "unknown" outside a git checkout). Run at every
# build (core/CMakeLists.txt), it rewrites OUT only when the text changes, so a build after a commit
# names that commit and recompiles one file.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY "${SRC}" OUTPUT_VARIABLE hash
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR NOT hash)
  set(hash "unknown")
else()
  execute_process(COMMAND git diff --quiet HEAD -- WORKING_DIRECTORY "${SRC}" RESULT_VARIABLE dirty
    OUTPUT_QUIET ERROR_QUIET)
  if(dirty EQUAL 1)
    string(APPEND hash "-dirty")
  endif()
endif()
string(CONCAT text "// Generated at build time by cmake/GitHash.cmake: the commit this program was built from.\n"
         "#include \"core/version.h\"\n\nnamespace cratersim {\nconst char* const kGitHash = \"${hash}\";\n}\n")
set(old "")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
