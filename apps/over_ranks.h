// The icedem command under an MPI launcher (built with ICEDEM_MPI): the one MPI entry point of
// `icedem sweep`, `icedem calibrate` and `icedem invert`. Every rank loads the same input, the
// ranks agree on it, rank 0 runs the command with its work spread over the ranks (the task farm
// of parallel/mpi_farm.h), the other ranks only compute tasks. docs/distributed.md.
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include "apps/commands.h"
#include "calibrate/dem/dem_forward.h"
#include "calibrate/problem/objective.h"
#include "parallel/mpi_farm.h"  // Farm, Compute: declared in every build, defined with MPI

namespace app {

// The options a command takes for running over ranks (registered in every build; without MPI
// they do nothing, since such a build refuses to run under a launcher).
struct RankOptions {
  int jobs = 1;         // tasks at once on every worker rank
  int master_jobs = 1;  // tasks at once on rank 0, besides scheduling
  double heartbeat_s = 1.0;
  double timeout_s = 60.0;
};
void add_rank_options(CLI::App* cmd, RankOptions& o);

// True when this process was started by an MPI launcher. A build without MPI throws
// Exit(kExitBadInput) when the launcher started more than one process (each would run the whole
// `what` into the same files); the message ends with `hint`.
bool over_ranks(const std::string& command, const std::string& what = "command",
                const std::string& hint = "");

// What a rank loaded, as the farm needs it: what it computes, and the fingerprint of what it
// computes with (every rank must have the same).
struct RankWork {
  std::string fingerprint;
  parallel::Compute compute;
};

struct RankJob {
  std::string command;  // "sweep": the prefix of its messages
  std::string input;    // what every rank loads, for the agreement's messages ("the sweep file")
  std::string files;    // what every rank must see ("sweep and base files")
  RankOptions options;
  const std::atomic<bool>* stop = nullptr;  // e.g. SIGINT: worker ranks leave (code 1)
};

// Runs a command over the ranks. Every rank calls load(), which returns its work (or throws
// Exit: bad input), and the ranks agree on it; rank 0 then runs client(farm, ranks), which puts
// its tasks on the farm, and the other ranks compute tasks until it is done. Every rank leaves
// with rank 0's exit status (client's Exit is said and rethrown on rank 0; the others throw
// Exit(code, "") when it is not 0). Only rank 0 prints results.
void run_on_ranks(const RankJob& job, const std::function<RankWork()>& load,
                  const std::function<void(parallel::Farm& farm, int ranks)>& client);

// calibrate and invert: load() returns the forward model; client(executor) runs the command
// with its forward runs on the ranks. quiet silences rank 0's start line.
void run_over_ranks(const std::string& command, const RankOptions& o, bool quiet,
                    const std::function<const cal::DemForward&()>& load,
                    const std::function<void(const cal::BatchExecutor&)>& client);

}  // namespace app
