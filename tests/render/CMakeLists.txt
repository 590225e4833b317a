# SPDX-License-Identifier: MIT
cratersim_add_test_suite(render_tests
  SOURCES render_test.cpp agreement_test.cpp chart_test.cpp
  LIBS cratersim::render cratersim::morphology)
