// The forward runs of `icedem calibrate` and `icedem invert` over MPI ranks
// (`mpirun -np N icedem calibrate ...`), built only with ICEDEM_MPI.
//
// Rank 0 runs the command itself (optimiser, journal, output: the only rank that writes files
// or prints results) on a client thread and hands every batch of forward points to a BatchExecutor
// (mpi_executor) that splits each point into single scene runs (point, compression or bending,
// replica) and queues them on a Farm. The Farm's service loop, on rank 0's main thread (the only
// thread that calls MPI), hands the runs to the worker ranks as they ask for work (dynamic
// scheduling, as in the sweep), runs some on rank 0's own compute threads, and gets every
// SceneRun back bit for bit; the point's strengths are then combined exactly as
// cal::DemForward::operator() combines them, so the command's output is the threaded one's,
// wall times aside, whatever the number of ranks.
//
// Workers (ranks 1..N-1) load the same problem, agree on its fingerprint (dist::agree), and then
// only serve runs until rank 0 says stop (serve_tasks). Failure handling is the sweep's: every
// worker sends a heartbeat every heartbeat_s; one silent for timeout_s is presumed dead and its
// runs in flight go back to the front of the queue (a late result of a run already delivered is
// ignored; copies are equal); rank 0 pings the workers and a worker that hears nothing from it
// for timeout_s gives up. Whether the job survives a rank's death at all is mpirun's choice
// (--enable-recovery, docs/distributed.md).
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "calibrate/dem_forward.h"
#include "calibrate/objective.h"
#include "parallel/mpi_farm.h"

namespace dist {

struct FarmOptions {
  int jobs = 1;              // compute threads per worker rank
  int master_jobs = 1;       // compute threads on rank 0 (0: it only schedules)
  double heartbeat_s = 1.0;  // a worker's heartbeat and rank 0's ping period
  double timeout_s = 60.0;   // silence after which a worker (or rank 0) is presumed dead
  std::function<void(const std::string&)> log;  // rank 0: events (a rank presumed dead, back)
};

// Rank 0's task farm: tasks and results are opaque byte strings, so the farm knows nothing of
// what it runs. run() may be called from any thread but the main one, which runs serve().
class Farm {
 public:
  using Compute = std::function<std::string(const std::string& task)>;  // pure, thread-safe
  using Done = std::function<void(std::size_t i, const std::string& result)>;

  // local: rank 0's compute threads run tasks through it (o.master_jobs of them; at least one
  // when there is no other rank).
  Farm(const Session& mpi, FarmOptions o, Compute local);
  ~Farm();
  Farm(const Farm&) = delete;
  Farm& operator=(const Farm&) = delete;

  // Runs every task; done(i, result) once per task as it finishes (from the main thread or a
  // compute thread of rank 0, one at a time per batch is not promised). Returns when all are
  // done; throws std::runtime_error when nobody is left to compute (every worker presumed dead
  // and no compute thread on rank 0).
  void run(const std::vector<std::string>& tasks, const Done& done);

  // The main thread: serves the workers until finished() is true (polled), then tells every
  // worker to stop with exit code `code()`.
  void serve(const std::function<bool()>& finished, const std::function<int()>& code);

  std::size_t reassigned() const;  // runs taken back from presumed-dead workers

 private:
  struct State;  // queue, batches, workers, compute threads (dist/mpi_forward.cpp)
  std::unique_ptr<State> st_;
};

// Ranks 1..N-1: asks rank 0 for tasks whenever one of its o.jobs threads is idle, computes
// them, sends the results back; returns rank 0's stop code, or 1 with `message` when rank 0 was
// silent for o.timeout_s.
int serve_tasks(const Session& mpi, const FarmOptions& o, const Farm::Compute& compute,
                std::string& message);

// Runs client(farm) on a thread of its own while this (the main) thread serves the farm; then
// stops the workers with client's return value, which run_master returns. An exception of the
// client is the client's business: catch it there, return its exit code and rethrow after.
int run_master(const Session& mpi, const FarmOptions& o, Farm::Compute local,
               const std::function<int(Farm&)>& client);

// ---- forward runs of a DemForward on the farm ----

// A scene run as the farm carries it (every number bit for bit).
std::string encode(const cal::SceneTask& t);
cal::SceneTask decode_task(const std::string& b);  // throws std::runtime_error when malformed
std::string encode(const cal::SceneRun& r);
cal::SceneRun decode_run(const std::string& b);  // throws std::runtime_error when malformed

// What every rank computes: a task's SceneRun (a malformed task: a Refused run saying so).
Farm::Compute scene_compute(const cal::DemForward& forward);

// The BatchExecutor that splits each point into forward.tasks(), runs them on the farm and
// combines them with forward.combine(): the same Strengths as forward(p) bit for bit. `threads`
// is ignored (the ranks' threads are FarmOptions'). forward and farm must outlive it.
cal::BatchExecutor mpi_executor(Farm& farm, const cal::DemForward& forward);

}  // namespace dist
