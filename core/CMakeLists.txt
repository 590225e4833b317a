# SPDX-License-Identifier: MIT
# core: errors, logging, formatting, materials, scene files. No heavy dependencies in its headers.
execute_process(COMMAND git rev-parse --short=12 HEAD
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}" OUTPUT_VARIABLE CRATERSIM_GIT_HASH
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT CRATERSIM_GIT_HASH)
  set(CRATERSIM_GIT_HASH "unknown")
endif()
configure_file(version.h.in "${CMAKE_CURRENT_BINARY_DIR}/include/core/version.h" @ONLY)

add_library(cratersim_core STATIC
  contact_models.cpp embedded.cpp errors.cpp fields.cpp capacity.cpp format.cpp input_file.cpp log.cpp output_file.cpp material.cpp report.cpp scene.cpp)
add_library(cratersim::core ALIAS cratersim_core)
target_include_directories(cratersim_core PUBLIC
  "${PROJECT_SOURCE_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/include")
target_link_libraries(cratersim_core PUBLIC cratersim::flags Eigen3::Eigen PRIVATE tomlplusplus::tomlplusplus)
target_compile_definitions(cratersim_core PRIVATE TOML_EXCEPTIONS=1)

file(GLOB_RECURSE CRATERSIM_DATASET_FILES CONFIGURE_DEPENDS
  "${PROJECT_SOURCE_DIR}/datasets/*.toml" "${PROJECT_SOURCE_DIR}/datasets/*.csv")
cratersim_embed_files(cratersim_core "${PROJECT_SOURCE_DIR}/datasets" ${CRATERSIM_DATASET_FILES})
