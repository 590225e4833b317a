# SPDX-License-Identifier: MIT
cratersim_add_test_suite(core_tests
  SOURCES material_test.cpp report_test.cpp
  LIBS cratersim::core)
