# SPDX-License-Identifier: MIT
cratersim_add_test_suite(core_tests
  SOURCES capacity_test.cpp check_test.cpp material_test.cpp output_file_test.cpp scene_test.cpp report_test.cpp
  LIBS cratersim::core)
