# SPDX-License-Identifier: MIT
# Every third-party dependency is found here, once, from Debian 12's packages
# (scripts/setup installs them). Each module links only what it uses.

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus 3.3 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 1.10 REQUIRED COMPONENTS C)
# zlib (HDF5's own compression library): CRC-32 of checkpoint files.
find_package(ZLIB REQUIRED)
# Open MPI (Debian's libopenmpi-dev): sweeps across the nodes of a cluster (pipeline/sweep_mpi.cpp only).
find_package(MPI 3.0 REQUIRED COMPONENTS CXX)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
# PLplot (Debian: libplplot-dev, and plplot-driver-cairo for PNG): charts; render/chart.cpp only.
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot-c++)

# OpenCV: Debian's libopencv-dev (the only package with OpenCVConfig.cmake) pulls Qt, VTK and
# FFmpeg, about 150 packages. We need core, imgproc and imgcodecs only, which Debian ships as
# libopencv-{core,imgproc,imgcodecs}-dev without a CMake config, so we import them ourselves.
find_package(OpenCV 4 QUIET COMPONENTS core imgproc imgcodecs)
if(NOT OpenCV_FOUND)
  find_path(CRATERSIM_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
  foreach(component core imgproc imgcodecs)
    find_library(CRATERSIM_OPENCV_${component}_LIBRARY opencv_${component} REQUIRED)
    add_library(opencv_${component} UNKNOWN IMPORTED)
    set_target_properties(opencv_${component} PROPERTIES
      IMPORTED_LOCATION "${CRATERSIM_OPENCV_${component}_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${CRATERSIM_OPENCV_INCLUDE_DIR}")
  endforeach()
  set_property(TARGET opencv_imgproc APPEND PROPERTY INTERFACE_LINK_LIBRARIES opencv_core)
  set_property(TARGET opencv_imgcodecs APPEND PROPERTY INTERFACE_LINK_LIBRARIES opencv_imgproc)
  set(OpenCV_LIBS opencv_core opencv_imgproc opencv_imgcodecs)
endif()

# CGAL 5 is header-only; keep it inside the .cpp files that need it (compile time).
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
find_package(CGAL 5.5 REQUIRED)

# GDAL (Debian: libgdal-dev) reads and writes GeoTIFF elevation maps; morphology/dem_io.cpp only.
find_package(GDAL CONFIG QUIET)
if(NOT GDAL_FOUND)
  find_package(GDAL 3 REQUIRED)
endif()

if(CRATERSIM_BUILD_TESTS)
  find_package(GTest 1.12 REQUIRED)
endif()
