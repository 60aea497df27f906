// Runs an expanded sweep over worker threads into a crash-safe io::TableFile.
//
// Each finished run is one row, appended (and so written through to disk, atomically) as soon as
// it finishes: a SIGKILL loses at most the runs in flight. Running the same sweep against the
// same output resumes: the rows already there are kept and their runs skipped. A table written
// for another sweep (another fingerprint) is refused with io::TableMismatch unless restart.
//
// Where the runs execute is pluggable (SweepOptions::executor): by default a pool of threads in
// this process; study/sweep_mpi.h hands them to MPI ranks instead and keeps everything else
// (table, resume, fingerprint refusal, final ordering) here, so both paths write the same table.
//
// Results do not depend on the number of workers: every run is a pure function of its
// configuration (dem::simulate), and once the table is complete its rows are rewritten in run
// order, so two complete tables of one sweep are equal cell for cell except the wall time.
//
// Columns (units in each column's `unit` attribute):
//   index, point, scene                      run identity (Sweep::runs)
//   <axis key> ...                           one per axis, as the sweep file wrote the values
//   sigma_n_b_MPa, sigma_s_b_MPa, mu_b       the bond parameters of the run, axes or not
//   status, message                          dem::Status text ("ok", "diverged", ...), or "error"
//   sigma_MPa                                sigma_c (compression, Eq. 10) or sigma_f (Eq. 11)
//   peak_force_N, strain_at_peak, deflection_mm, modulus_GPa
//   broken_tension, broken_shear, particles, bonds, steps, dt_s, failed_step
//   contact_lost_step                        the loading tool lost contact before any break (-1:
//   never) wall_s                                   wall-clock time of the run (not reproducible)
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "dem/result.h"
#include "dem/simulate.h"
#include "io/json.h"
#include "io/table_file.h"
#include "study/sweep.h"

namespace study {

inline constexpr const char* kSweepTableKind = "sweep";

struct SweepProgress {
  std::size_t total = 0;    // runs in the sweep
  std::size_t done = 0;     // runs in the table, resumed ones included
  std::size_t resumed = 0;  // runs found in the table at the start
  std::size_t failed = 0;   // runs in the table whose status is not "ok"
  std::size_t running = 0;  // runs in flight
  double elapsed_s = 0;     // since run_sweep started
  double eta_s = std::numeric_limits<double>::quiet_NaN();  // NaN until a run has finished
  const RunPoint* last = nullptr;  // the run just finished; nullptr for the first call
  std::string last_status;
};

// What an executor reports back to run_sweep. Every member is thread-safe.
struct SweepSink {
  // A run was handed out (+1), or came back or was taken back (-1): the progress' running count.
  std::function<void(int)> running;
  // A finished run's row (run_sweep_point's); written through to the table before it returns.
  // Returns false when the sweep must stop (the table cannot be written). A run delivered a second
  // time (e.g. by a worker presumed dead that came back) is ignored.
  std::function<bool(const RunPoint&, const io::Row&)> finished;
  // True once SweepOptions::cancel is set or a write failed: hand out no more runs, cancel the
  // runs in flight if possible.
  std::function<bool()> stopped;
};

// Runs every run of `pending` (hand them out in this order), reporting each finished one through
// `sink`; returns when all are delivered or sink.stopped(). A cancelled run is not delivered.
using SweepExecutor =
    std::function<void(const Sweep&, const std::vector<const RunPoint*>& pending, SweepSink& sink)>;

// The packing hook of a run (dem/packing_progress.h), or an empty one.
using RunPacking = std::function<dem::PackingHook(const RunPoint& r)>;

struct SweepOptions {
  int jobs = 0;          // worker threads (of the default executor); 0 = all cores
  bool restart = false;  // discard an existing output instead of resuming it
  // Called once before the first run and after every finished run, under the table's lock.
  std::function<void(const SweepProgress&)> progress;
  // Set to true (e.g. from a signal handler) to stop: runs in flight are cancelled, not written.
  const std::atomic<bool>* cancel = nullptr;
  // Where the runs execute; empty = `jobs` threads in this process.
  SweepExecutor executor;
  // A random sample's packing trials, on the default executor (observing only).
  RunPacking packing;
};

struct SweepSummary {
  std::size_t total = 0, resumed = 0, ran = 0, failed = 0;
  bool complete = false;   // every run of the sweep is in the table
  bool cancelled = false;  // stopped through SweepOptions::cancel
  double wall_s = 0;
  std::vector<std::string> failures;  // one line per failed run in the table, by index
};

// The table layout of a sweep: columns, fingerprint, kind "sweep", the sweep file and the
// resolved base configurations as text datasets.
io::TableSpec sweep_table_spec(const Sweep& s);

// The row of one finished run.
io::Row sweep_row(const Sweep& s, const RunPoint& r, const dem::Result& result);

// One run as its table row: dem::simulate, an exception becoming status "error" with its message.
// std::nullopt when the run was cancelled through hooks.cancel (not a result).
std::optional<io::Row> run_sweep_point(const Sweep& s, const RunPoint& r, const dem::Hooks& hooks);

// Runs what the table at `out` lacks, holding its io::OutputLock throughout. Throws
// io::TableMismatch for a table of another sweep, io::OutputBusy while another process writes
// it, std::runtime_error when the table cannot be written.
SweepSummary run_sweep(const Sweep& s, const std::string& out, const SweepOptions& options = {});

// run_sweep with the messages of `icedem sweep`, for the CLI and icedem.sweep alike: a table of
// another sweep is an io::TableMismatch "<out>: ...", an output another process writes an
// io::OutputBusy "sweep: --out ...".
SweepSummary run_sweep_table(const Sweep& s, const std::string& out, const SweepOptions& options);

// The summary of `icedem sweep --json`: sweep (its name), runs, points, scenes, resumed, ran,
// failed, complete, wall_s, out, fingerprint, failures (one line per failed run).
io::Json sweep_summary_json(const Sweep& s, const SweepSummary& sum, const std::string& out);

// Columns whose values legitimately differ between two runs of one sweep.
const std::vector<std::string>& nondeterministic_columns();

}  // namespace study
