// Sweeps over MPI ranks (`mpirun -np N icedem sweep FILE.toml --out X.h5`), built only with the
// CMake option ICEDEM_MPI (on when find_package(MPI) finds an MPI).
//
// Rank 0 is the master and the only process that touches the output: it runs cal::run_sweep with
// an executor (cal::SweepExecutor) that hands the runs out over MPI, so opening, resuming,
// refusing a table of another sweep, writing every finished row through, and the final rewrite in
// run order are the threaded sweep's own code. The table is the same table, cell for cell (wall
// time aside), whatever the number of ranks or threads: every run is a pure function of its
// configuration, every rank expands the same sweep file itself, and the fingerprints of all ranks
// are compared before any run.
//
// Scheduling is dynamic: a worker asks for a run whenever one of its threads is idle, the master
// answers with the next pending run in run order (runs differ in length). The master also computes
// with `master_jobs` threads of its own, so N ranks are N compute slots. Each finished row is sent
// back (cells bit for bit) and appended by the master.
//
// Failure handling. Every worker sends a heartbeat every `heartbeat_s`; a worker silent for
// `timeout_s` is presumed dead and its runs in flight go back to the front of the queue (a late
// result of a presumed-dead worker is still accepted, the first copy of a run wins; the copies are
// equal). The master pings the workers likewise, and a worker that hears nothing from the master
// for `timeout_s` gives up. Whether the job survives a rank's death at all is the launcher's
// choice: Open MPI 4.1's mpirun aborts the whole job when a rank dies unless it is started with
// `--enable-recovery --mca orte_abort_on_non_zero_status 0` (docs/distributed.md). Either way the
// table on disk holds every run finished before the failure and a rerun resumes it.
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include "study/sweep.h"
#include "study/sweep_runner.h"
#include "parallel/mpi_farm.h"  // Session, launched_by_mpi

namespace dist {

struct MpiSweepOptions {
  int jobs = 1;           // compute threads per worker rank
  int master_jobs = -1;   // compute threads on rank 0; -1 = jobs
  bool restart = false;
  double heartbeat_s = 1.0;  // a worker's heartbeat and the master's ping period
  double timeout_s = 60.0;   // silence after which a worker (or the master) is presumed dead
  std::function<void(const cal::SweepProgress&)> progress;  // rank 0 only
  const std::atomic<bool>* cancel = nullptr;                // SIGINT/SIGTERM, every rank
  std::function<void(const std::string&)> log;              // rank 0: events (dead workers)
};

// The outcome on every rank. On rank 0 `summary` is cal::run_sweep's; elsewhere only `exit_code`
// and `message` matter (what rank 0 decided, or this worker's own failure).
struct MpiSweepResult {
  cal::SweepSummary summary;
  int exit_code = 0;     // 0, 1 (interrupted, lost master, table not writable), 2 (bad input)
  std::string message;   // for rank 0 and for a worker's own failure; "" otherwise
  std::size_t reassigned = 0;  // runs taken back from presumed-dead workers (rank 0)
};

// Every rank calls this with what it made of the sweep file: `load_code` 0 and the sweep, or the
// exit code and message of its load error. Collective at the start (all ranks must call it);
// after that only point-to-point messages, so a dead rank cannot hang a collective.
MpiSweepResult run_sweep_mpi(const Session& mpi, int load_code, const std::string& load_message,
                             const cal::Sweep& s, const std::string& out,
                             const MpiSweepOptions& o);

}  // namespace dist
