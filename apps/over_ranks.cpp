#include "apps/over_ranks.h"

#include <algorithm>
#include <cstdio>
#include <exception>

#include "apps/exit_codes.h"
#include "calibrate/workflow/journal.h"
#include "parallel/launcher.h"
#ifdef ICEDEM_HAVE_MPI
#include "calibrate/dem/forward_mpi.h"
#endif

namespace app {

void add_rank_options(CLI::App* cmd, RankOptions& o) {
#ifdef ICEDEM_HAVE_MPI
  cmd->add_option("--jobs", o.jobs,
                  "Under mpirun: scene runs at once on every worker rank (default 1)")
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

bool over_ranks(const std::string& command, const std::string& what, const std::string& hint) {
#ifdef ICEDEM_HAVE_MPI
  (void)command, (void)what, (void)hint;
  return parallel::launched_by_mpi();
#else
  if (parallel::launched_processes() > 1)
    throw Exit(kExitBadInput, command +
                                  ": started by mpirun, but this icedem is built without MPI "
                                  "(ICEDEM_MPI=OFF): every rank would run the whole " +
                                  what + "; run it without mpirun" + hint);
  return false;
#endif
}

#ifdef ICEDEM_HAVE_MPI
namespace {

// The body of a command run under mpirun, inside its Session: an Exit or error is said at once,
// as main() would say it, and passed on without its message. MPI_Finalize (the Session's end) is
// a fence, and once a worker has exited non-zero mpirun may end rank 0 before main() gets to
// print.
template <class Body>
void say_exits_now(Body&& body) {
  try {
    body();
  } catch (const std::exception& e) {
    const Exit x = exit_of(e);
    if (x.what()[0]) std::fprintf(stderr, "icedem: %s\n", x.what());
    std::fflush(stderr);
    throw Exit(x.code, "");
  }
}

// load() on this rank, then the agreement of all ranks; throws the Exit every rank leaves with
// when they do not agree.
RankWork load_and_agree(const parallel::Session& mpi, const RankJob& job,
                        const std::function<RankWork()>& load) {
  const bool master = mpi.rank() == 0;
  RankWork work;
  int code = 0;
  std::string message;
  try {
    work = load();
  } catch (const Exit& e) {
    code = e.code == 0 ? kExitFailure : e.code;
    message = e.what();
  } catch (const std::exception& e) {
    const Exit x = exit_of(e);
    code = x.code;
    message = x.code == kExitBadInput ? std::string(x.what()) : job.command + ": " + e.what();
  }
  std::string why;
  const int verdict = parallel::agree(mpi, code, message, code == 0 ? work.fingerprint : "",
                                      job.input, job.files, why);
  if (verdict != 0) {
    if (!master && !why.empty()) std::fprintf(stderr, "icedem: %s\n", why.c_str());
    throw Exit(verdict, master ? why : "");
  }
  return work;
}

parallel::FarmOptions farm_options(const RankJob& job) {
  parallel::FarmOptions fo;
  fo.jobs = job.options.jobs;
  fo.master_jobs = job.options.master_jobs;
  fo.heartbeat_s = job.options.heartbeat_s;
  fo.timeout_s = job.options.timeout_s;
  fo.stop_workers = job.stop;
  return fo;
}

}  // namespace
#endif

#ifdef ICEDEM_HAVE_MPI
namespace {

// run_on_ranks inside its Session: the agreement, then rank 0 the master, the others workers.
void run_ranks_body(parallel::Session& mpi, parallel::StartupWatchdog& startup, const RankJob& job,
                    const std::function<RankWork()>& load,
                    const std::function<void(parallel::Farm& farm, int ranks)>& client) {
  say_exits_now([&] {
    const RankWork work = load_and_agree(mpi, job, load);
    startup.disarm();
    parallel::FarmOptions fo = farm_options(job);
    if (mpi.rank() != 0) {
      std::string m;
      const int rc = parallel::serve_tasks(mpi, fo, work.compute, m);
      if (!m.empty()) std::fprintf(stderr, "icedem: %s\n", m.c_str());
      if (rc != 0) throw Exit(rc, "");
      return;
    }
    // Events (a rank presumed dead, back) are printed even with --quiet.
    fo.log = [&job](const std::string& line) {
      std::fprintf(stderr, "%s: %s\n", job.command.c_str(), line.c_str());
    };
    std::exception_ptr error;
    parallel::run_master(mpi, fo, work.compute, [&](parallel::Farm& farm) {
      try {
        client(farm, mpi.size());
        return kExitOk;
      } catch (const std::exception& e) {
        error = std::current_exception();
        return exit_of(e).code;
      } catch (...) {
        error = std::current_exception();
        return kExitFailure;
      }
    });
    if (error) std::rethrow_exception(error);
  });
}

}  // namespace
#endif

void run_on_ranks(const RankJob& job, const std::function<RankWork()>& load,
                  const std::function<void(parallel::Farm& farm, int ranks)>& client) {
#ifdef ICEDEM_HAVE_MPI
  // Start-up (MPI_Init, the agreement) waits on every rank: bounded, so that a rank killed in
  // it fails the job instead of hanging it.
  parallel::StartupWatchdog startup(std::max(30.0, 2 * job.options.timeout_s));
  parallel::Session mpi;
  const auto leave_if_lost = [&](int code) {
    if (mpi.lost_ranks() == 0) return;
    if (mpi.rank() == 0)
      std::fprintf(stderr, "%s: ranks lost: %d (presumed dead; their runs went to other ranks)\n",
                   job.command.c_str(), mpi.lost_ranks());
    mpi.leave(code);  // MPI_Finalize would wait on the dead rank (parallel::Session)
  };
  try {
    run_ranks_body(mpi, startup, job, load, client);
  } catch (const std::exception& e) {
    leave_if_lost(exit_of(e).code);
    throw;
  }
  leave_if_lost(kExitOk);
#else
  (void)job, (void)load, (void)client;
  throw Exit(kExitFailure, "this icedem is built without MPI");
#endif
}

void run_over_ranks(const std::string& command, const RankOptions& o, bool quiet,
                    const std::function<const cal::DemForward&()>& load,
                    const std::function<void(const cal::BatchExecutor&)>& client) {
#ifdef ICEDEM_HAVE_MPI
  const cal::DemForward* forward = nullptr;
  const RankJob job{command, "the " + command + " problem", "calibration, base run and pairs files",
                    o};
  const auto work = [&] {
    forward = &load();
    // The workers compute with the forward model alone: its resolved base runs (and replicas)
    // are what every rank must share.
    return RankWork{cal::fingerprint_of(forward->resolved_text()), cal::scene_compute(*forward)};
  };
  run_on_ranks(job, work, [&](parallel::Farm& farm, int ranks) {
    if (!quiet)
      std::fprintf(stderr,
                   "%s: %d MPI ranks (rank 0 runs the %s and writes its output), %d scene run%s at "
                   "once per worker rank, %d on rank 0\n",
                   command.c_str(), ranks, command.c_str(), o.jobs, o.jobs == 1 ? "" : "s",
                   ranks == 1 ? std::max(1, o.master_jobs) : o.master_jobs);
    struct Reassigned {  // said however the client ends
      parallel::Farm& farm;
      const std::string& command;
      ~Reassigned() {
        if (const std::size_t n = farm.reassigned())
          std::fprintf(stderr, "%s: %zu scene run%s reassigned from presumed-dead ranks\n",
                       command.c_str(), n, n == 1 ? "" : "s");
      }
    } said{farm, command};
    client(cal::farm_executor(farm, *forward));
  });
#else
  (void)command, (void)o, (void)quiet, (void)load, (void)client;
  throw Exit(kExitFailure, "this icedem is built without MPI");
#endif
}

}  // namespace app
