# SPDX-License-Identifier: MIT
# One GoogleTest runner per module (tests/<module>/), registered with ctest.
# Labels: `unit` (fast, every run, also under sanitizers), `physics` (long physics checks),
# `fuzz` (the seeded hostile-input suite, a few minutes).
include(GoogleTest)

set(CRATERSIM_TEST_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")

# Scratch folders and child-process helpers shared by all suites.
add_library(cratersim_test_support STATIC support/test_support.cpp)
target_include_directories(cratersim_test_support PUBLIC "${PROJECT_SOURCE_DIR}")
target_compile_definitions(cratersim_test_support PRIVATE CRATERSIM_BINARY="$<TARGET_FILE:cratersim>"
  CRATERSIM_TEST_CACHE_DIR="${CMAKE_BINARY_DIR}/test-cache")
target_link_libraries(cratersim_test_support PUBLIC cratersim::flags)

# cratersim_add_test_suite(NAME SOURCES a.cpp b.cpp LIBS lib1 lib2 [LABELS unit] [TIMEOUT s])
function(cratersim_add_test_suite name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} cratersim_test_support GTest::gtest GTest::gtest_main)
  add_dependencies(${name} cratersim)
  target_compile_definitions(${name} PRIVATE
    CRATERSIM_TEST_DATA_DIR="${CRATERSIM_TEST_DATA_DIR}"
    CRATERSIM_BINARY="$<TARGET_FILE:cratersim>")
  # OpenMP threads wait asleep, as cratersim itself makes them (app/main.cpp): ctest runs two
  # tests at once on 2 cores, and two processes of spinning 2-thread teams took the cores from
  # each other (the small tiled bed's test: 6 s alone, 79 s beside its twin spinning, 12-14 s
  # asleep; past 1200 s in CI while its wall stage also ran to the 4 s cap).
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT} ENVIRONMENT "OMP_WAIT_POLICY=passive")
endfunction()

foreach(module core io sim morphology render pipeline app fuzz)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt")
    add_subdirectory(${module})
  endif()
endforeach()
