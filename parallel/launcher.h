// What an MPI launcher (mpirun, mpiexec, srun) leaves in the environment of the processes it
// starts, read without initialising MPI: whether this process was started by one, how many it
// started and which one this is. Every build has it: one built without MPI uses it to refuse to
// run as several copies of itself.
#pragma once

namespace parallel {

// True when an MPI launcher started this process (Open MPI, PMI/PMIx, MPICH's Hydra, MVAPICH):
// an MPI build takes its MPI path only then, so a plain `icedem sweep` never initialises MPI.
bool launched_by_mpi();

// The number of processes the launcher (or srun) started; 1 when none says.
int launched_processes();

// This process's rank as the launcher numbers it; 0 when none says.
int launched_rank();

}  // namespace parallel
