# SPDX-License-Identifier: MIT
# The main job and sweeps called in-process (pipeline/impact_job.h, sweep.h): observer calls, stop
# and resume bit for bit, a killed sweep restarted, refusals. Prepares tiny beds: physics.
cratersim_add_test_suite(pipeline_tests
  SOURCES impact_job_test.cpp sweep_test.cpp
  LIBS cratersim::pipeline
  LABELS physics
  TIMEOUT 900)
