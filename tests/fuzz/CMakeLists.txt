# SPDX-License-Identifier: MIT
# The hostile-input suite (label `fuzz`, part of the release test preset): seeded mutations of every
# input through the built command. CRATERSIM_FUZZ_SEED, _CASE, _SCALE, _KEEP: see fuzz_test.cpp.
cratersim_add_test_suite(fuzz_tests
  SOURCES fuzz_test.cpp ../io/support.cpp
  LIBS cratersim::io cratersim::morphology HDF5::HDF5 GDAL::GDAL ZLIB::ZLIB ${OpenCV_LIBS}
  LABELS fuzz
  TIMEOUT 900)
target_compile_definitions(fuzz_tests PRIVATE CRATERSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
