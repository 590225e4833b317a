# SPDX-License-Identifier: MIT
# The run file: round trips, refusals of damaged files, crash safety, the `cratersim info` command.
# The tests damage files with raw HDF5, so they link it themselves (cratersim::io keeps it private).
cratersim_add_test_suite(io_tests
  SOURCES support.cpp checkpoint_test.cpp run_file_test.cpp refusal_test.cpp crash_test.cpp info_cli_test.cpp
    table_test.cpp
  LIBS cratersim::io HDF5::HDF5)
# info_cli_test runs the built command.
add_dependencies(io_tests cratersim)
