// Sweeps over MPI ranks (`mpirun -np N icedem sweep FILE.toml --out X.h5`), built only with the
// CMake option ICEDEM_MPI: the sweep's runs as tasks of the task farm (parallel/mpi_farm.h).
//
// Rank 0 is the only process that touches the output: it runs study::run_sweep with an executor
// (farm_executor) that puts the pending runs on the farm, so opening, resuming, refusing a table
// of another sweep, writing every finished row through, and the final rewrite in run order are
// the threaded sweep's own code. A task is a run index, its result the run's row (cells bit for
// bit), computed by every rank with sweep_compute from the sweep file it expanded itself (the
// ranks' fingerprints are compared before any run). The table is the same table, cell for cell
// (wall time aside), whatever the number of ranks or threads: every run is a pure function of
// its configuration. On a failure the table holds every run finished before it, and a rerun
// resumes it.
#pragma once

#include "parallel/mpi_farm.h"
#include "study/sweep.h"
#include "study/sweep_runner.h"

namespace study {

// What every rank computes: run index -> its row. A cancelled run reports nothing; an index that
// is not a run of `s` throws. A random sample's packing reports its trials through packing.
parallel::Compute sweep_compute(const Sweep& s, RunPacking packing = {});

// Rank 0's executor: the pending runs on the farm (in that order), each row to sink.finished as
// it comes back. A stopped sink drops the runs not yet done. farm must outlive it.
SweepExecutor farm_executor(parallel::Farm& farm);

}  // namespace study
