// `icedem calibrate` and `icedem invert` under an MPI launcher (built with ICEDEM_MPI): every
// rank loads the same problem, rank 0 runs the command with its forward runs spread over the
// ranks (dist/mpi_forward.h), the other ranks only serve forward runs. docs/distributed.md.
#pragma once

#include <functional>
#include <string>

#include "apps/commands.h"
#include "calibrate/dem_forward.h"
#include "calibrate/objective.h"

namespace app {

// The options a command takes for running over ranks (registered in every build; without MPI
// they do nothing, since such a build refuses to run under a launcher).
struct RankOptions {
  int jobs = 1;              // scene runs at once on every worker rank
  int master_jobs = 1;       // scene runs at once on rank 0, besides scheduling
  double heartbeat_s = 1.0;
  double timeout_s = 60.0;
};
void add_rank_options(CLI::App* cmd, RankOptions& o);

// True when this process was started by an MPI launcher. A build without MPI throws
// Exit(kExitBadInput) when the launcher started more than one process (each would run the whole
// command into the same files).
bool over_ranks(const std::string& command);

// Runs the command over the ranks. Every rank calls load(), which returns the forward model (or
// throws Exit: bad input), and the ranks agree on it; rank 0 then runs client(executor), whose
// forward runs go to the ranks, and the other ranks serve runs until it is done. Every rank
// leaves with rank 0's exit status (client's Exit is rethrown on rank 0; the others throw
// Exit(code, "") when it is not 0). Only rank 0 prints results; quiet silences its start line.
void run_over_ranks(const std::string& command, const RankOptions& o, bool quiet,
                    const std::function<const cal::DemForward&()>& load,
                    const std::function<void(const cal::BatchExecutor&)>& client);

}  // namespace app
