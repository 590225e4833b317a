# SPDX-License-Identifier: MIT
# The main job called in-process (pipeline/impact_job.h): observer calls, stop and resume bit for
# bit, refusals. Prepares a tiny bed: physics.
cratersim_add_test_suite(pipeline_tests
  SOURCES impact_job_test.cpp
  LIBS cratersim::pipeline
  LABELS physics
  TIMEOUT 900)
