# SPDX-License-Identifier: MIT
# The command line as a user meets it: exit codes, error lines, --help, --json, files written.
cratersim_add_test_suite(app_tests
  SOURCES cli_test.cpp render_cli_test.cpp
  LIBS cratersim::core cratersim::io cratersim::render)
