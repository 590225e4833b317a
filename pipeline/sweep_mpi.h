// SPDX-License-Identifier: MIT
// A sweep across the ranks of an MPI job (`mpirun -np N cratersim sweep SWEEP.toml`): rank 0
// hands out the cases one at a time (CaseQueue: in order, no two preparations of one bed), the
// other ranks run them (run_sweep_case) and write each case's run file themselves, and rank 0
// writes the summary after every case: the same files as the sweep on one machine. The output
// folder and the bed cache must be on a file system every rank sees (a cluster's shared home or
// scratch). Rank 0 only hands out and waits (it sleeps between polls: it costs no core), so
// N ranks run N - 1 cases at once. A job that dies (a rank killed, the allocation's time up)
// loses only the cases in flight: run the same command again and it goes on.
// MPI stays inside sweep_mpi.cpp.
#pragma once

#include "pipeline/sweep.h"

namespace cratersim::pipeline {

/// Whether this process was started by an MPI launcher (mpirun/mpiexec of Open MPI or MPICH,
/// Slurm's srun with PMI/PMIx): then `cratersim sweep` runs as one rank of an MPI sweep.
bool started_by_mpi_launcher();

struct MpiSweepResult {
    SweepResult sweep;  ///< filled on rank 0
    int rank = 0, size = 1;
};

/// Runs the plan over MPI_COMM_WORLD (MPI_Init and MPI_Finalize inside). `coordinator` hears
/// rank 0's case_started/case_ended (with the worker's wall time) and is asked stop_requested();
/// `worker` hears a worker's own cases and their jobs. With one rank, rank 0 runs the sweep
/// itself. Threads per case: options.threads, else the scene's run.threads, except that a
/// scene's "all cores" (0) becomes the node's cores shared among the worker ranks on the node.
/// \throws IoError when the output folder cannot be written (on rank 0: the job is aborted).
MpiSweepResult run_sweep_mpi(const SweepPlan& plan, const SweepOptions& options, SweepObserver& coordinator,
                             SweepObserver& worker);

}  // namespace cratersim::pipeline
