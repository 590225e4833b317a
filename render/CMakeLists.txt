# SPDX-License-Identifier: MIT
# render: off-screen OpenGL 4.5 core views through OSMesa. GL headers stay in sphere_pass.cpp,
# OpenCV (annotation, PNG) in views.cpp and image.cpp; PLplot (charts) in chart.cpp.
add_library(cratersim_render STATIC chart.cpp image.cpp sphere_pass.cpp views.cpp)
add_library(cratersim::render ALIAS cratersim_render)
target_link_libraries(cratersim_render
  PUBLIC cratersim::core
  PRIVATE PkgConfig::OSMESA PkgConfig::PLPLOT opencv_imgproc opencv_imgcodecs)
