// `icedem sweep FILE.toml --out FILE.h5 [--jobs N] [--restart] [--quiet] [--dry-run]`: the
// product of a sweep file's axes, run over worker threads into a crash-safe HDF5 table that a
// second call resumes (study/sweep.h, study/sweep_runner.h).
//
// Under an MPI launcher (`mpirun -np N icedem sweep ...`, built with ICEDEM_MPI) the runs go to
// the ranks instead (study/sweep_mpi.h, apps/over_ranks.h, docs/distributed.md); the table is
// the same.
//
// Exit status: 0 when the table is complete (runs that diverged are rows with their status, and
// are listed on stderr); 2 for a bad sweep file or an output that belongs to another sweep; 1 if
// interrupted (SIGINT, SIGTERM: the finished runs are kept) or the table cannot be written.
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>

#include "apps/commands.h"
#include "apps/common.h"
#include "apps/over_ranks.h"
#include "io/errors.h"
#include "parallel/launcher.h"
#include "study/sweep.h"
#include "study/sweep_runner.h"
#ifdef ICEDEM_HAVE_MPI
#include "study/sweep_mpi.h"
#endif

namespace app {

namespace {

struct SweepArgs {
  std::string file;
  std::string out;
  int jobs = 0;
  bool restart = false;
  bool quiet = false;
  bool dry_run = false;
  bool json = false;         // the summary as one JSON object (study::sweep_summary_json)
  int master_jobs = -1;      // MPI: compute threads on rank 0 (-1: --jobs)
  double heartbeat_s = 1.0;  // MPI
  double timeout_s = 60.0;   // MPI
  std::string section;       // --section: both scenes' section rule, after the file's [set]
};

// Set by SIGINT and SIGTERM; a lock-free atomic store is async-signal-safe.
std::atomic<bool> g_interrupted{false};
extern "C" void on_signal(int) {
  g_interrupted.store(true);
}

std::string duration_text(double s) {
  if (!std::isfinite(s)) return "--";
  const long t = std::lround(s);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, t / 60 % 60);
  else if (t >= 60)
    std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%lds", t);
  return buf;
}

// One line about once every 5 s (every run on a terminal, rewritten in place) and a last one.
std::function<void(const study::SweepProgress&)> progress_printer(const study::Sweep& s) {
  const bool tty = ::isatty(STDERR_FILENO);
  auto last = std::make_shared<double>(-1e9);
  const std::size_t n_scenes = s.scenes.size();
  return [tty, last, n_scenes, &s](const study::SweepProgress& p) {
    const bool final = p.done == p.total;
    if (!p.last) {
      std::fprintf(stderr, "sweep %s: %zu runs (%zu points x %zu scenes), %zu already done\n",
                   s.name.c_str(), p.total, p.total / std::max<std::size_t>(1, n_scenes), n_scenes,
                   p.resumed);
      return;
    }
    if (!tty && !final && p.elapsed_s - *last < 5.0) return;
    *last = p.elapsed_s;
    char line[256];
    std::snprintf(
        line, sizeof line,
        "sweep: %zu/%zu done, %zu failed, %zu running, %s elapsed, ETA %s (run %zu %s: %s)", p.done,
        p.total, p.failed, p.running, duration_text(p.elapsed_s).c_str(),
        duration_text(p.eta_s).c_str(), p.last->index, s.scenes[p.last->scene].c_str(),
        p.last_status.c_str());
    if (tty)
      std::fprintf(stderr, "\r%s\x1b[K%s", line, final ? "\n" : "");
    else
      std::fprintf(stderr, "%s\n", line);
  };
}

// A random sample's packing trials (apps/common.h): "sweep: run 12 compression seed 3: packing
// trial ..."; a worker rank under mpirun says "sweep: rank N: run ...". quiet: none.
study::RunPacking packing_printer(const study::Sweep& s, bool quiet) {
  if (quiet) return {};
  const int rank = parallel::launched_rank();
  const std::string prefix = rank > 0 ? "sweep: rank " + std::to_string(rank) : "sweep";
  return [prefix, &s](const study::RunPoint& r) {
    return stderr_packing_progress(prefix + ": run " + std::to_string(r.index) + " " +
                                   s.scenes[r.scene] + " seed " +
                                   std::to_string(r.config.material.seed));
  };
}

void dry_run(const study::Sweep& s) {
  std::printf("sweep %s: %zu runs = %zu points x %zu scenes (", s.name.c_str(), s.runs.size(),
              s.points(), s.scenes.size());
  for (std::size_t k = 0; k < s.scenes.size(); ++k)
    std::printf("%s%s", k ? ", " : "", s.scenes[k].c_str());
  std::printf(")\n");
  for (const study::Axis& a : s.axes) {
    std::printf("  %s: %zu values:", a.key.c_str(), a.values.size());
    for (const study::AxisValue& v : a.values) std::printf(" %s", study::to_text(v).c_str());
    std::printf("\n");
  }
  std::printf("  fingerprint %s\n", s.fingerprint.c_str());
}

// The sweep into a.out; a failure to write the table as the Exit it is, on threads or ranks
// alike (bad input, a table of another sweep or a busy output, is io::is_bad_input's).
study::SweepSummary run_into_table(const study::Sweep& s, const SweepArgs& a,
                                   const study::SweepOptions& o) {
  try {
    return study::run_sweep_table(s, a.out, o);
  } catch (const parallel::NoRanksLeft& e) {
    throw Exit(kExitFailure,
               std::string("sweep: ") + e.what() + "; run the same command again to resume");
  } catch (const std::exception& e) {
    if (io::is_bad_input(e)) throw;
    throw Exit(kExitFailure, std::string("sweep: ") + e.what());
  }
}

void summary_lines(const study::Sweep& s, const SweepArgs& a, const study::SweepSummary& sum,
                   const std::string& extra) {
  const std::size_t in_table = sum.resumed + sum.ran;
  if (sum.cancelled || !sum.complete)
    throw Exit(kExitFailure, "sweep: interrupted with " + std::to_string(in_table) + " of " +
                                 std::to_string(sum.total) + " runs in " + a.out +
                                 "; run the same command again to resume");
  for (std::size_t i = 0; i < sum.failures.size() && i < 20; ++i)
    std::fprintf(stderr, "sweep: failed: %s\n", sum.failures[i].c_str());
  if (sum.failures.size() > 20)
    std::fprintf(stderr, "sweep: ... and %zu more failed runs (status column of %s)\n",
                 sum.failures.size() - 20, a.out.c_str());
  if (a.json) {
    std::printf("%s\n", study::sweep_summary_json(s, sum, a.out).str().c_str());
    return;
  }
  std::printf("sweep %s: %zu runs in %s (%zu resumed, %zu run now, %zu failed), wall %s%s\n",
              s.name.c_str(), sum.total, a.out.c_str(), sum.resumed, sum.ran, sum.failed,
              duration_text(sum.wall_s).c_str(), extra.c_str());
  std::printf("  next: icedem analyze %s\n", a.out.c_str());
}

struct SignalGuard {
  struct sigaction old_int {
  }, old_term{};
  SignalGuard() {
    g_interrupted = false;
    struct sigaction act {};
    act.sa_handler = on_signal;
    sigemptyset(&act.sa_mask);
    ::sigaction(SIGINT, &act, &old_int);
    ::sigaction(SIGTERM, &act, &old_term);
  }
  ~SignalGuard() {
    ::sigaction(SIGINT, &old_int, nullptr);
    ::sigaction(SIGTERM, &old_term, nullptr);
  }
};

#ifdef ICEDEM_HAVE_MPI
// Every rank runs this; rank 0 prints, the others only report their own failures.
void sweep_on_ranks(const SweepArgs& a) {
  RankJob job{"sweep", "the sweep file", "sweep and base files", {}, &g_interrupted};
  job.options.jobs = a.jobs > 0 ? a.jobs : 1;
  job.options.master_jobs = a.master_jobs < 0 ? job.options.jobs : a.master_jobs;
  job.options.heartbeat_s = a.heartbeat_s;
  job.options.timeout_s = a.timeout_s;
  study::Sweep s;
  std::optional<SignalGuard>
      signals;  // installed inside the MPI session, as MPI_Init may set its own
  const auto work = [&] {
    signals.emplace();
    s = study::load_sweep(a.file, a.section);
    if (a.out.empty()) throw Exit(kExitBadInput, "sweep: --out FILE.h5 is required");
    return RankWork{s.fingerprint, study::sweep_compute(s, packing_printer(s, a.quiet))};
  };
  run_on_ranks(job, work, [&](parallel::Farm& farm, int ranks) {
    study::SweepOptions o;
    o.restart = a.restart;
    o.cancel = &g_interrupted;
    o.executor = study::farm_executor(farm);
    if (!a.quiet) {
      o.progress = progress_printer(s);
      std::fprintf(stderr,
                   "sweep: %d MPI ranks (rank 0 schedules and writes %s), %d thread%s per "
                   "worker rank, %d on rank 0\n",
                   ranks, a.out.c_str(), job.options.jobs, job.options.jobs == 1 ? "" : "s",
                   job.options.master_jobs);
    }
    const study::SweepSummary sum = run_into_table(s, a, o);
    std::string extra = ", " + std::to_string(ranks) + (ranks == 1 ? " MPI rank" : " MPI ranks");
    if (const std::size_t n = farm.reassigned())
      extra += ", " + std::to_string(n) + (n == 1 ? " run" : " runs") + " reassigned";
    summary_lines(s, a, sum, extra);
  });
}
#endif

void sweep_command(const SweepArgs& a) {
  const bool ranks = over_ranks("sweep", "sweep", " (--jobs N threads)");
  if (a.dry_run) {
    // Nothing to run: rank 0 prints, the others need not even start MPI.
    if (parallel::launched_rank() == 0) dry_run(study::load_sweep(a.file, a.section));
    return;
  }
#ifdef ICEDEM_HAVE_MPI
  if (ranks) return sweep_on_ranks(a);
#else
  (void)ranks;
#endif
  const study::Sweep s = study::load_sweep(a.file, a.section);
  if (a.out.empty()) throw Exit(kExitBadInput, "sweep: --out FILE.h5 is required");
  study::SweepOptions o;
  o.jobs = a.jobs;
  o.restart = a.restart;
  o.cancel = &g_interrupted;
  if (!a.quiet) o.progress = progress_printer(s);
  o.packing = packing_printer(s, a.quiet);
  study::SweepSummary sum;
  {
    SignalGuard signals;
    sum = run_into_table(s, a, o);
  }
  summary_lines(s, a, sum, "");
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  auto a = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Run the product of a sweep file's axes into a resumable HDF5 table");
  cmd->add_option("file", a->file, "Sweep file (TOML), e.g. examples/paper_study.toml")->required();
  cmd->add_option("--out", a->out,
                  "Output table (HDF5); an existing one of the same sweep resumes");
#ifdef ICEDEM_HAVE_MPI
  cmd->add_option("--jobs", a->jobs,
                  "Worker threads (default 0: all cores; under mpirun: threads per rank, "
                  "default 1)")
      ->check(CLI::Range(0, 1024));
#else
  cmd->add_option("--jobs", a->jobs, "Worker threads (default 0: all cores)")
      ->check(CLI::Range(0, 1024));
#endif
#ifdef ICEDEM_HAVE_MPI
  cmd->add_option("--master-jobs", a->master_jobs,
                  "Under mpirun: compute threads on rank 0 besides scheduling (default: --jobs)")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--mpi-heartbeat", a->heartbeat_s,
                  "Under mpirun: heartbeat period of every rank, seconds (default 1)")
      ->check(CLI::Range(0.01, 3600.0));
  cmd->add_option("--mpi-timeout", a->timeout_s,
                  "Under mpirun: a rank silent this long (seconds) is presumed dead and its runs "
                  "are handed to others (default 60)")
      ->check(CLI::Range(0.1, 86400.0));
#endif
  add_section_option(cmd, a->section);
  cmd->add_flag("--restart", a->restart, "Discard an existing output instead of resuming it");
  cmd->add_flag("--quiet", a->quiet, "No progress on stderr");
  cmd->add_flag("--dry-run", a->dry_run, "Validate and list the axes, run nothing");
  cmd->add_flag("--json", a->json,
                "Print the summary as one JSON object on stdout (keys of study/sweep_runner.h)");
  cmd->footer(
      "Exit status: 0 the table is complete (runs that failed are rows with their status), 1 "
      "interrupted or the table cannot be written (run the same command again to resume), 2 a bad "
      "sweep file, an output that belongs to another sweep (see --restart) or one another "
      "icedem is writing."
#ifdef ICEDEM_HAVE_MPI
      " Under mpirun rank 0 schedules the runs over the ranks and writes the table "
      "(docs/distributed.md)."
#endif
  );
  cmd->callback([a] { sweep_command(*a); });
}

}  // namespace app
