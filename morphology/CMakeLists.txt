# SPDX-License-Identifier: MIT
# morphology: elevation maps, crater extraction, metrics, shape classes, DEM files.
# OpenCV, CGAL and GDAL stay inside the .cpp files; the public headers use our own types only.
add_library(cratersim_morphology STATIC
  analyze.cpp
  crater.cpp
  dem_io.cpp
  cv_adapters.cpp
  elevation.cpp
  fate.cpp
  grain_scale.cpp
  outline_io.cpp
  polygon.cpp
  shape_class.cpp
  stability.cpp
  synthetic.cpp)
add_library(cratersim::morphology ALIAS cratersim_morphology)
target_link_libraries(cratersim_morphology
  PUBLIC cratersim::core
  PRIVATE ${OpenCV_LIBS} CGAL::CGAL GDAL::GDAL)
# GCC 12 reports a false -Wmaybe-uninitialized inside CGAL's Polygon_2::is_simple instantiation.
set_source_files_properties(crater.cpp PROPERTIES COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>")
