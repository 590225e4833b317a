# SPDX-License-Identifier: MIT
cratersim_add_test_suite(morphology_tests
  SOURCES crater_test.cpp dem_input_test.cpp dem_io_test.cpp elevation_test.cpp fate_test.cpp grain_scale_test.cpp
    shape_class_test.cpp
  LIBS cratersim::morphology ${OpenCV_LIBS} GDAL::GDAL ZLIB::ZLIB)
cratersim_add_test_suite(morphology_physics_tests
  SOURCES stability_sweep_test.cpp
  LIBS cratersim::morphology
  LABELS physics)
