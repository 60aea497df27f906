// Starts the built icedem under mpirun from a test (MPI builds only: ICEDEM_MPIEXEC), with a
// time limit, so that a hang is a failure and never a stuck ctest.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

namespace mpi_test {

struct Launch {
  int ranks = 2;
  std::vector<std::string> mpirun_extra;  // e.g. --enable-recovery
  std::vector<std::string> args;          // icedem arguments
  std::string kill;                       // ICEDEM_MPI_TEST_KILL
  std::string log;                        // stderr to this file ("" = /dev/null)
  std::string out;                        // stdout to this file ("" = /dev/null)
};

inline pid_t spawn(const Launch& l) {
  std::vector<std::string> argv = {ICEDEM_MPIEXEC, "-np", std::to_string(l.ranks),
                                   "--oversubscribe"};
  if (::geteuid() == 0) argv.push_back("--allow-run-as-root");
  argv.insert(argv.end(), l.mpirun_extra.begin(), l.mpirun_extra.end());
  argv.push_back(ICEDEM_BINARY);
  argv.insert(argv.end(), l.args.begin(), l.args.end());
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> cargv;
    for (std::string& s : argv) cargv.push_back(s.data());
    cargv.push_back(nullptr);
    // Containers that forbid process_vm_readv break Open MPI's shared-memory single copy;
    // plain copies work everywhere and the tests move small messages.
    ::setenv("OMPI_MCA_btl_vader_single_copy_mechanism", "none", 1);
    if (!l.kill.empty())
      ::setenv("ICEDEM_MPI_TEST_KILL", l.kill.c_str(), 1);
    else
      ::unsetenv("ICEDEM_MPI_TEST_KILL");
    const int null = ::open("/dev/null", O_WRONLY);
    auto file = [&](const std::string& p) {
      return p.empty() ? null : ::open(p.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    };
    ::dup2(file(l.out), STDOUT_FILENO);
    ::dup2(file(l.log), STDERR_FILENO);
    ::execv(cargv[0], cargv.data());
    ::_exit(127);
  }
  return pid;
}

// Waits at most `limit`; a job that hangs is terminated (SIGTERM: mpirun then kills its ranks)
// and reported as -1000.
inline int wait_exit(pid_t pid, std::chrono::seconds limit = std::chrono::seconds(120)) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  int status = 0;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGTERM);
      ::waitpid(pid, &status, 0);
      return -1000;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

// The job, bounded (wait_exit): a job with a SIGKILLed rank must leave mpirun too (its ranks
// skip MPI_Finalize, whose fence would wait on the dead one: parallel::Session), so a hang fails.
inline int run(const Launch& l) {
  return wait_exit(spawn(l));
}

}  // namespace mpi_test
