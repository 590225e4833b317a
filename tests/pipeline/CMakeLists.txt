# SPDX-License-Identifier: MIT
# The main job and sweeps called in-process (pipeline/impact_job.h, sweep.h): observer calls, stop
# and resume bit for bit, a killed sweep restarted, refusals. Prepares tiny beds: physics.
cratersim_add_test_suite(pipeline_tests
  SOURCES impact_job_test.cpp sweep_test.cpp study_run_test.cpp
  LIBS cratersim::pipeline
  LABELS physics
  TIMEOUT 900)
# Sweep charts from a summary CSV (sweep_charts.h): reading, every chart, counts, the fit. Fast.
cratersim_add_test_suite(sweep_charts_tests
  SOURCES sweep_charts_test.cpp
  LIBS cratersim::pipeline cratersim::render)
# Speed-accuracy studies: the plan from a study file and the errors from a summary. Fast.
cratersim_add_test_suite(study_tests
  SOURCES study_test.cpp
  LIBS cratersim::pipeline cratersim::render)
