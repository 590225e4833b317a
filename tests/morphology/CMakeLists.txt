# SPDX-License-Identifier: MIT
cratersim_add_test_suite(morphology_tests
  SOURCES elevation_test.cpp
  LIBS cratersim::morphology)
