# SPDX-License-Identifier: MIT
# The command line as a user meets it: exit codes, error lines, --help, --json.
cratersim_add_test_suite(app_tests
  SOURCES cli_test.cpp
  LIBS cratersim::core)
