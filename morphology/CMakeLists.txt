# SPDX-License-Identifier: MIT
# morphology: elevation maps, crater extraction, metrics, shape classes, DEM files.
# OpenCV, CGAL and GDAL stay inside the .cpp files; the public headers use our own types only.
add_library(cratersim_morphology STATIC
  cv_adapters.cpp
  elevation.cpp)
add_library(cratersim::morphology ALIAS cratersim_morphology)
target_link_libraries(cratersim_morphology
  PUBLIC cratersim::core
  PRIVATE ${OpenCV_LIBS})
