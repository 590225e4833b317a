# SPDX-License-Identifier: MIT
cratersim_add_test_suite(app_tests
  SOURCES analyze_cli_test.cpp
  LIBS cratersim::morphology)
add_dependencies(app_tests cratersim)
