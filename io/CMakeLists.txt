# SPDX-License-Identifier: MIT
# io: the HDF5 run file and its XDMF sidecar (run_file.h). HDF5 is a private dependency: its
# headers appear only in io/'s own sources, never in a header a user of this library includes.
add_library(cratersim_io STATIC
  checkpoint.cpp run_file.cpp summary.cpp table.cpp detail/atomic_file.cpp detail/hdf5.cpp detail/xdmf.cpp)
add_library(cratersim::io ALIAS cratersim_io)
target_link_libraries(cratersim_io PUBLIC cratersim::core PRIVATE cratersim::flags HDF5::HDF5 ZLIB::ZLIB)
