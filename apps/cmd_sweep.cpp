// `icedem sweep FILE.toml --out FILE.h5 [--jobs N] [--restart] [--quiet] [--dry-run]`: the
// product of a sweep file's axes, run over worker threads into a crash-safe HDF5 table that a
// second call resumes (calibrate/sweep.h, calibrate/sweep_runner.h).
//
// Exit status: 0 when the table is complete (runs that diverged are rows with their status, and
// are listed on stderr); 2 for a bad sweep file or an output that belongs to another sweep; 1 if
// interrupted (SIGINT, SIGTERM: the finished runs are kept) or the table cannot be written.
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <memory>
#include <thread>

#include "apps/commands.h"
#include "calibrate/sweep.h"
#include "calibrate/sweep_runner.h"

namespace app {

namespace {

struct SweepArgs {
  std::string file;
  std::string out;
  int jobs = 0;
  bool restart = false;
  bool quiet = false;
  bool dry_run = false;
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
std::function<void(const cal::SweepProgress&)> progress_printer(const cal::Sweep& s) {
  const bool tty = ::isatty(STDERR_FILENO);
  auto last = std::make_shared<double>(-1e9);
  const std::size_t n_scenes = s.scenes.size();
  return [tty, last, n_scenes, &s](const cal::SweepProgress& p) {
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

void dry_run(const cal::Sweep& s) {
  std::printf("sweep %s: %zu runs = %zu points x %zu scenes (", s.name.c_str(), s.runs.size(),
              s.points(), s.scenes.size());
  for (std::size_t k = 0; k < s.scenes.size(); ++k)
    std::printf("%s%s", k ? ", " : "", s.scenes[k].c_str());
  std::printf(")\n");
  for (const cal::Axis& a : s.axes) {
    std::printf("  %s: %zu values:", a.key.c_str(), a.values.size());
    for (const cal::AxisValue& v : a.values) std::printf(" %s", cal::to_text(v).c_str());
    std::printf("\n");
  }
  std::printf("  fingerprint %s\n", s.fingerprint.c_str());
}

void sweep_command(const SweepArgs& a) {
  cal::Sweep s;
  try {
    s = cal::load_sweep(a.file);
  } catch (const io::ConfigError& e) {
    throw Exit(kExitBadInput, e.what());
  } catch (const dem::ParameterError& e) {
    throw Exit(kExitBadInput, a.file + ": " + e.what());
  }
  if (a.dry_run) {
    dry_run(s);
    return;
  }
  if (a.out.empty()) throw Exit(kExitBadInput, "sweep: --out FILE.h5 is required");

  cal::SweepOptions o;
  o.jobs = a.jobs;
  o.restart = a.restart;
  o.cancel = &g_interrupted;
  if (!a.quiet) o.progress = progress_printer(s);
  g_interrupted = false;
  struct sigaction act {
  }, old_int{}, old_term{};
  act.sa_handler = on_signal;
  sigemptyset(&act.sa_mask);
  ::sigaction(SIGINT, &act, &old_int);
  ::sigaction(SIGTERM, &act, &old_term);
  cal::SweepSummary sum;
  try {
    sum = cal::run_sweep(s, a.out, o);
  } catch (const io::TableMismatch& e) {
    ::sigaction(SIGINT, &old_int, nullptr);
    ::sigaction(SIGTERM, &old_term, nullptr);
    throw Exit(kExitBadInput, a.out + ": " + e.what());
  } catch (const std::exception& e) {
    ::sigaction(SIGINT, &old_int, nullptr);
    ::sigaction(SIGTERM, &old_term, nullptr);
    throw Exit(kExitFailure, std::string("sweep: ") + e.what());
  }
  ::sigaction(SIGINT, &old_int, nullptr);
  ::sigaction(SIGTERM, &old_term, nullptr);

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
  std::printf("sweep %s: %zu runs in %s (%zu resumed, %zu run now, %zu failed), wall %s\n",
              s.name.c_str(), sum.total, a.out.c_str(), sum.resumed, sum.ran, sum.failed,
              duration_text(sum.wall_s).c_str());
  std::printf("  next: icedem analyze %s\n", a.out.c_str());
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  auto a = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Run the product of a sweep file's axes into a resumable HDF5 table");
  cmd->add_option("file", a->file, "Sweep file (TOML), e.g. examples/paper_study.toml")->required();
  cmd->add_option("--out", a->out,
                  "Output table (HDF5); an existing one of the same sweep resumes");
  cmd->add_option("--jobs", a->jobs, "Worker threads (default 0: all cores)")
      ->check(CLI::Range(0, 1024));
  cmd->add_flag("--restart", a->restart, "Discard an existing output instead of resuming it");
  cmd->add_flag("--quiet", a->quiet, "No progress on stderr");
  cmd->add_flag("--dry-run", a->dry_run, "Validate and list the axes, run nothing");
  cmd->footer(
      "Exit status: 0 the table is complete (runs that failed are rows with their status), 1 "
      "interrupted or the table cannot be written (run the same command again to resume), 2 a bad "
      "sweep file or an output that belongs to another sweep (see --restart).");
  cmd->callback([a] { sweep_command(*a); });
}

}  // namespace app
