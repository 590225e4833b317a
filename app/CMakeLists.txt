# SPDX-License-Identifier: MIT
# app: the `cratersim` command. Parses arguments and calls the libraries; no logic of its own.
add_executable(cratersim main.cpp cmd_bench.cpp cmd_check.cpp)
target_link_libraries(cratersim PRIVATE cratersim::core cratersim::sim CLI11::CLI11)
