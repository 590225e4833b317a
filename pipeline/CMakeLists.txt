# SPDX-License-Identifier: MIT
# pipeline: the jobs composed of the modules, as functions: the bed cache (sim + io), the run's
# analysis (morphology) and standard views (render), and the main job, run_impact() (impact_job.h),
# which `cratersim run` calls and sweeps, studies and tests call in-process.
add_library(cratersim_pipeline STATIC bed_cache.cpp impact_job.cpp progress.cpp run_analysis.cpp run_views.cpp sweep.cpp
  detail/sweep_file.cpp study.cpp compare.cpp)
add_library(cratersim::pipeline ALIAS cratersim_pipeline)
target_include_directories(cratersim_pipeline PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(cratersim_pipeline
  PUBLIC cratersim::core cratersim::io cratersim::sim cratersim::morphology cratersim::render
  PRIVATE cratersim::flags tomlplusplus::tomlplusplus)

# The MPI sweep (mpirun -np N cratersim sweep ...): MPI's headers and libraries stay here.
add_library(cratersim_sweep_mpi STATIC sweep_mpi.cpp)
add_library(cratersim::sweep_mpi ALIAS cratersim_sweep_mpi)
target_link_libraries(cratersim_sweep_mpi PUBLIC cratersim::pipeline PRIVATE cratersim::flags MPI::MPI_CXX)
# Sweep charts from a summary (`cratersim plot`).
target_sources(cratersim_pipeline PRIVATE sweep_charts.cpp)
