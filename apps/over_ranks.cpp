#include "apps/over_ranks.h"

#include <cstdio>
#include <cstdlib>
#include <exception>

#include "calibrate/journal.h"
#ifdef ICEDEM_HAVE_MPI
#include "calibrate/forward_mpi.h"
#endif

namespace app {

void add_rank_options(CLI::App* cmd, RankOptions& o) {
#ifdef ICEDEM_HAVE_MPI
  cmd->add_option("--jobs", o.jobs, "Under mpirun: scene runs at once on every worker rank (default 1)")
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--master-jobs", o.master_jobs,
                  "Under mpirun: scene runs at once on rank 0 besides scheduling (default 1)")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--mpi-heartbeat", o.heartbeat_s,
                  "Under mpirun: heartbeat period of every rank, seconds (default 1)")
      ->check(CLI::Range(0.01, 3600.0));
  cmd->add_option("--mpi-timeout", o.timeout_s,
                  "Under mpirun: a rank silent this long (seconds) is presumed dead and its runs "
                  "are handed to others (default 60)")
      ->check(CLI::Range(0.1, 86400.0));
#else
  (void)cmd;
  (void)o;
#endif
}

bool over_ranks(const std::string& command) {
#ifdef ICEDEM_HAVE_MPI
  (void)command;
  return dist::launched_by_mpi();
#else
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "MPI_LOCALNRANKS", "SLURM_STEP_NUM_TASKS"})
    if (const char* e = std::getenv(v); e && std::atoi(e) > 1)
      throw Exit(kExitBadInput, command + ": started by mpirun, but this icedem is built without MPI "
                                          "(ICEDEM_MPI=OFF): every rank would run the whole command; "
                                          "run it without mpirun");
  return false;
#endif
}

void run_over_ranks(const std::string& command, const RankOptions& o, bool quiet,
                    const std::function<const cal::DemForward&()>& load,
                    const std::function<void(const cal::BatchExecutor&)>& client) {
#ifdef ICEDEM_HAVE_MPI
  dist::Session mpi;
  say_exits_now([&] {
    const bool master = mpi.rank() == 0;
    int code = 0;
    std::string message;
    const cal::DemForward* forward = nullptr;
    try {
      forward = &load();
    } catch (const Exit& e) {
      code = e.code == 0 ? kExitFailure : e.code;
      message = e.what();
    } catch (const std::exception& e) {
      code = kExitFailure;
      message = command + ": " + e.what();
    }
    // The workers compute with the forward model alone: its resolved base runs (and replicas) are
    // what every rank must share.
    const std::string fingerprint = forward ? cal::fingerprint_of(forward->resolved_text()) : "";
    std::string why;
    const int verdict = dist::agree(mpi, code, message, fingerprint, "the " + command + " problem",
                                    "calibration, base run and pairs files", why);
    if (verdict != 0) {
      if (!master && !why.empty()) std::fprintf(stderr, "icedem: %s\n", why.c_str());
      throw Exit(verdict, master ? why : "");
    }

    dist::FarmOptions fo;
    fo.jobs = o.jobs;
    fo.master_jobs = o.master_jobs;
    fo.heartbeat_s = o.heartbeat_s;
    fo.timeout_s = o.timeout_s;
    if (!master) {
      std::string m;
      const int rc = dist::serve_tasks(mpi, fo, dist::scene_compute(*forward), m);
      if (!m.empty()) std::fprintf(stderr, "icedem: %s\n", m.c_str());
      if (rc != 0) throw Exit(rc, "");
      return;
    }
    // Events (a rank presumed dead, back) are printed even with --quiet, as in the sweep.
    fo.log = [command](const std::string& line) { std::fprintf(stderr, "%s: %s\n", command.c_str(), line.c_str()); };
    if (!quiet)
      std::fprintf(stderr,
                   "%s: %d MPI ranks (rank 0 runs the %s and writes its output), %d scene run%s at "
                   "once per worker rank, %d on rank 0\n",
                   command.c_str(), mpi.size(), command.c_str(), o.jobs, o.jobs == 1 ? "" : "s",
                   mpi.size() == 1 ? std::max(1, o.master_jobs) : o.master_jobs);
    std::exception_ptr error;
    dist::run_master(mpi, fo, dist::scene_compute(*forward), [&](dist::Farm& farm) {
      int rc = kExitOk;
      try {
        client(dist::mpi_executor(farm, *forward));
      } catch (const Exit& e) {
        error = std::current_exception();
        rc = e.code;
      } catch (...) {
        error = std::current_exception();
        rc = kExitFailure;
      }
      if (const std::size_t n = farm.reassigned())
        std::fprintf(stderr, "%s: %zu scene run%s reassigned from presumed-dead ranks\n",
                     command.c_str(), n, n == 1 ? "" : "s");
      return rc;
    });
    if (error) std::rethrow_exception(error);
  });
#else
  (void)command, (void)o, (void)quiet, (void)load, (void)client;
  throw Exit(kExitFailure, "this icedem is built without MPI");
#endif
}

}  // namespace app
