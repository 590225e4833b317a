# SPDX-License-Identifier: MIT
cratersim_add_test_suite(morphology_tests
  SOURCES crater_test.cpp elevation_test.cpp
  LIBS cratersim::morphology)
