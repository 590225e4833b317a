# SPDX-License-Identifier: MIT
# render: off-screen OpenGL 4.5 core views through OSMesa. GL headers stay in sphere_pass.cpp,
# OpenCV (annotation, PNG) in views.cpp and image.cpp.
add_library(cratersim_render STATIC image.cpp sphere_pass.cpp views.cpp)
add_library(cratersim::render ALIAS cratersim_render)
target_link_libraries(cratersim_render
  PUBLIC cratersim::core
  PRIVATE PkgConfig::OSMESA opencv_imgproc opencv_imgcodecs)
