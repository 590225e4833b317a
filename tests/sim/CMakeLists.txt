# SPDX-License-Identifier: MIT
cratersim_add_test_suite(sim_tests
  SOURCES bed_prep_test.cpp contact_batch_test.cpp contact_test.cpp golden_test.cpp impact_test.cpp sleep_test.cpp
    solver_test.cpp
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
# The bed protocol on a tiny bed, and the tiled bed (a few minutes).
cratersim_add_test_suite(sim_bed_physics_tests
  SOURCES bed_protocol_test.cpp
  LIBS cratersim::sim
  LABELS physics
  TIMEOUT 1200)
# The paper's three packing fractions from the shipped calibration (0.559, 0.590: about 15
# minutes each on 2 shared cores; 0.638: about 5), so not in the default run (CI's time);
# `scripts/test --long` runs them.
cratersim_add_test_suite(sim_bed_long_tests
  SOURCES bed_phi_test.cpp
  LIBS cratersim::sim
  LABELS long
  TIMEOUT 3600)
