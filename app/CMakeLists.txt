# SPDX-License-Identifier: MIT
# app: the `cratersim` command. Parses arguments and calls the libraries; no logic of its own.
add_executable(cratersim main.cpp cmd_analyze.cpp cmd_check.cpp cmd_morphology_report.cpp)
target_link_libraries(cratersim PRIVATE cratersim::core cratersim::morphology CLI11::CLI11)
