# SPDX-License-Identifier: MIT
# sim: the DEM solver (particles, contact law, walls, neighbour lists, solver, bed preparation).
# Knows nothing of OpenCV, OpenGL or HDF5.
add_library(cratersim_sim STATIC
  bed.cpp bed_prep.cpp contact_model.cpp detail/contact_batch.cpp detail/distance_pass.cpp impact.cpp neighbor_list.cpp neighbor_sleep.cpp packing.cpp particles.cpp solver.cpp tiled_bed.cpp walls.cpp)
add_library(cratersim::sim ALIAS cratersim_sim)
target_link_libraries(cratersim_sim PUBLIC cratersim::core cratersim::flags Eigen3::Eigen OpenMP::OpenMP_CXX)
# sqrt without the errno branch (results unchanged: no negative arguments reach it, and errno is
# never read).
target_compile_options(cratersim_sim PRIVATE -fno-math-errno)
# The batch contact law is vectorised per lane of the scalar law: an FMA would round differently
# from the scalar multiply and add, so contraction stays off there (every build gives the same bits);
# -fno-trapping-math lets both sides of a select be computed in every lane (the same values: the
# floating-point flags are never read).
set_source_files_properties(detail/contact_batch.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-trapping-math")
# The distance pass has an AVX-512 build (with FMA available): no contraction, the same bits as the
# scalar pass.
set_source_files_properties(detail/distance_pass.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
