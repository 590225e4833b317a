# SPDX-License-Identifier: MIT
# The command line as a user meets it: exit codes, error lines, --help, --json, files written.
cratersim_add_test_suite(app_tests
  SOURCES analyze_cli_test.cpp bed_cli_test.cpp cli_test.cpp hostile_cli_test.cpp render_cli_test.cpp
  LIBS cratersim::core cratersim::io cratersim::morphology cratersim::render ${OpenCV_LIBS})
# The bed cache through the command line: prepares two tiny beds (minutes under sanitizers).
cratersim_add_test_suite(app_bed_tests
  SOURCES bed_cache_cli_test.cpp
  LIBS cratersim::core cratersim::io
  LABELS physics
  TIMEOUT 900)
# `cratersim run` on a tiny bed: a whole run, SIGKILL and --resume bit for bit, refusals.
cratersim_add_test_suite(app_run_tests
  SOURCES bench_cli_test.cpp run_cli_test.cpp
  LIBS cratersim::core cratersim::io
  LABELS physics
  TIMEOUT 900)
# `cratersim plot`: charts of a real sweep summary (tests/data/sweep/), refusals. Fast.
cratersim_add_test_suite(plot_cli_tests
  SOURCES plot_cli_test.cpp
  LIBS cratersim::render)
