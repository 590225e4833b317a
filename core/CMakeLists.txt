# SPDX-License-Identifier: MIT
# core: errors, logging, formatting, materials, scene files. No heavy dependencies in its headers.
configure_file(version.h.in "${CMAKE_CURRENT_BINARY_DIR}/include/core/version.h" @ONLY)
# The commit, at every build (not only at configure time): cmake/GitHash.cmake rewrites git_hash.cpp
# when HEAD (or the tree's cleanliness) changed.
set(CRATERSIM_GIT_HASH_CPP "${CMAKE_CURRENT_BINARY_DIR}/git_hash.cpp")
set(CRATERSIM_GIT_HASH_ARGS -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CRATERSIM_GIT_HASH_CPP}
  -P "${PROJECT_SOURCE_DIR}/cmake/GitHash.cmake")
execute_process(COMMAND "${CMAKE_COMMAND}" ${CRATERSIM_GIT_HASH_ARGS})
add_custom_target(cratersim_git_hash COMMAND "${CMAKE_COMMAND}" ${CRATERSIM_GIT_HASH_ARGS}
  BYPRODUCTS "${CRATERSIM_GIT_HASH_CPP}" COMMENT "" VERBATIM)

add_library(cratersim_core STATIC
  contact_models.cpp embedded.cpp errors.cpp fields.cpp capacity.cpp format.cpp input_file.cpp log.cpp output_file.cpp material.cpp report.cpp scene.cpp
  "${CRATERSIM_GIT_HASH_CPP}")
add_dependencies(cratersim_core cratersim_git_hash)
add_library(cratersim::core ALIAS cratersim_core)
target_include_directories(cratersim_core PUBLIC
  "${PROJECT_SOURCE_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/include")
target_link_libraries(cratersim_core PUBLIC cratersim::flags Eigen3::Eigen PRIVATE tomlplusplus::tomlplusplus)
target_compile_definitions(cratersim_core PRIVATE TOML_EXCEPTIONS=1)

file(GLOB_RECURSE CRATERSIM_DATASET_FILES CONFIGURE_DEPENDS
  "${PROJECT_SOURCE_DIR}/datasets/*.toml" "${PROJECT_SOURCE_DIR}/datasets/*.csv")
cratersim_embed_files(cratersim_core "${PROJECT_SOURCE_DIR}/datasets" ${CRATERSIM_DATASET_FILES})
