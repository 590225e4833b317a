# SPDX-License-Identifier: MIT
cratersim_add_test_suite(sim_tests
  SOURCES bed_prep_test.cpp contact_test.cpp solver_test.cpp
  LIBS cratersim::sim)
# Replaces the global operator new to count allocations: its own executable.
cratersim_add_test_suite(sim_alloc_tests
  SOURCES alloc_test.cpp
  LIBS cratersim::sim)
cratersim_add_test_suite(sim_physics_tests
  SOURCES physics_test.cpp
  LIBS cratersim::sim
  LABELS physics
  TIMEOUT 900)
# The bed protocol on a tiny bed, and the paper's three packing fractions from the shipped
# calibration (a few minutes each).
cratersim_add_test_suite(sim_bed_physics_tests
  SOURCES bed_phi_test.cpp bed_protocol_test.cpp
  LIBS cratersim::sim
  LABELS physics
  TIMEOUT 1200)
