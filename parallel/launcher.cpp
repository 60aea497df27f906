#include "parallel/launcher.h"

#include <algorithm>
#include <cstdlib>
#include <iterator>

namespace parallel {

namespace {

// Every launcher variable icedem reads, once. `mpi`: its presence means an MPI launcher started
// this process; `size`: its value is the number of processes; `rank`: this process's rank (the
// first one set wins, in this order).
struct Variable {
  const char* name;
  bool mpi, size, rank;
};
constexpr Variable kVariables[] = {
    {"OMPI_COMM_WORLD_SIZE", true, true, false},  // Open MPI
    {"OMPI_COMM_WORLD_RANK", false, false, true},
    {"PMIX_RANK", true, false, true},  // PMIx (Open MPI 5, srun --mpi=pmix)
    {"PMI_RANK", true, false, true},   // PMI-1/2 (MPICH's Hydra, srun --mpi=pmi2)
    {"PMI_SIZE", true, true, false},
    {"MPI_LOCALNRANKS", true, true, false},        // MPICH's Hydra
    {"MV2_COMM_WORLD_SIZE", true, false, false},   // MVAPICH
    {"SLURM_STEP_NUM_TASKS", false, true, false},  // srun, with or without MPI
};

}  // namespace

bool launched_by_mpi() {
  return std::any_of(std::begin(kVariables), std::end(kVariables),
                     [](const Variable& v) { return v.mpi && std::getenv(v.name); });
}

int launched_processes() {
  int n = 1;
  for (const Variable& v : kVariables)
    if (const char* e = v.size ? std::getenv(v.name) : nullptr) n = std::max(n, std::atoi(e));
  return n;
}

int launched_rank() {
  for (const Variable& v : kVariables)
    if (const char* e = v.rank ? std::getenv(v.name) : nullptr) return std::atoi(e);
  return 0;
}

}  // namespace parallel
