// The forward runs of `icedem calibrate` and `icedem invert` over MPI ranks
// (`mpirun -np N icedem calibrate ...`), built only with ICEDEM_MPI: single scene runs as tasks
// of the task farm (parallel/mpi_farm.h).
//
// Rank 0 runs the command itself (optimiser, journal, output: the only rank that writes files or
// prints results) and hands every batch of forward points to a BatchExecutor (farm_executor) that
// splits each point into single scene runs (point, compression or bending, replica), runs them on
// the farm, and gets every SceneRun back bit for bit; the point's strengths are then combined
// exactly as cal::DemForward::operator() combines them, so the command's output is the threaded
// one's, wall times aside, whatever the number of ranks. Every rank computes with scene_compute
// from the problem it loaded itself (the ranks' fingerprints are compared first).
#pragma once

#include <string>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/problem/objective.h"
#include "parallel/mpi_farm.h"

namespace cal {

// A scene run as the farm carries it (every number bit for bit).
std::string encode(const SceneTask& t);
SceneTask decode_task(const std::string& b);  // throws std::runtime_error when malformed
std::string encode(const SceneRun& r);
SceneRun decode_run(const std::string& b);  // throws std::runtime_error when malformed

// What every rank computes: a task's SceneRun (a malformed task: a Refused run saying so). A
// forward run cannot be interrupted: it ignores the farm's cancel.
parallel::Compute scene_compute(const DemForward& forward);

// The BatchExecutor that splits each point into forward.tasks(), runs them on the farm and
// combines them with forward.combine(): the same Strengths as forward(p) bit for bit. `threads`
// is ignored (the ranks' threads are the farm's). forward and farm must outlive it.
BatchExecutor farm_executor(parallel::Farm& farm, const DemForward& forward);

}  // namespace cal
