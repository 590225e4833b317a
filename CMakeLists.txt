# SPDX-License-Identifier: MIT
# cratersim: impact cratering in granular media (DEM, morphology, rendering).
cmake_minimum_required(VERSION 3.25)
project(cratersim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CRATERSIM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CRATERSIM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(CRATERSIM_BUILD_BENCH "Build the benchmarks (bench/)" ON)
option(CRATERSIM_USE_CCACHE "Compile through ccache when it is installed" ON)

if(CRATERSIM_USE_CCACHE)
  find_program(CCACHE_PROGRAM ccache)
  if(CCACHE_PROGRAM)
    set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
    set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  endif()
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(CratersimDependencies)
include(CratersimWarnings)
include(CratersimEmbed)

# Modules in dependency order; app/ (the command line) comes last.
foreach(module core io sim morphology render pipeline app)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt")
    add_subdirectory(${module})
  endif()
endforeach()

if(CRATERSIM_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(CRATERSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
