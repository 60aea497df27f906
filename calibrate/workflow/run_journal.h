// Journals of finished forward runs, so that a killed `icedem invert` or `icedem validate` run
// again with the same arguments resumes: a memo of the runs, each row one finished run keyed by
// everything that determines it, kept in a crash-safe table (io::TableFile: sealed, a checksum
// per row, the whole file replaced atomically after each row). Before a batch runs, the runs the
// journal holds are taken from it; the rest run and are appended as each finishes. The runs
// are pure functions of their configuration, so a resumed command's output is the uninterrupted
// one, bit for bit apart from wall times; a SIGKILL loses only the runs in flight.
//
// - RunJournal of points (`invert`): a row per forward pair at a Point (sigma_n^b, sigma_s^b,
//   mu_b, which tests), with its Strengths; the forward itself (scenes, realizations) is part of
//   the problem's fingerprint.
// - RunJournal of scene runs (`validate`): a row per scene run, keyed by the run's resolved
//   configuration (io::to_toml of the parsed base, the point and the variant's edit: seed,
//   time-step fraction, speed, diameter), with its SceneRun.
//
// A file belongs to one problem (a fingerprint of the text the command gives: scenes, pairs or
// point, options): a journal of another problem is refused (io::TableMismatch) unless restart
// discards it; a damaged one (io::TableDamaged) names the file, the row and the column; a
// second writer is refused (io::OutputBusy, the lock of io/output_lock.h, held until the
// journal is destroyed).
#pragma once

#include <cstddef>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <tuple>

#include "calibrate/dem/ensemble.h"
#include "calibrate/problem/objective.h"
#include "calibrate/workflow/invert.h"
#include "io/output_lock.h"
#include "io/table_file.h"

namespace cal {

struct CalibrationConfig;

// What a journal holds a row of.
enum class RunKind {
  Point,  // a forward pair at a bond-parameter point (invert)
  Scene,  // one scene run of a validation (validate)
};

class RunJournal {
 public:
  // Resumes the journal at path when it holds the same problem (fingerprint_of(problem)),
  // creates it when absent; restart discards an existing file. The rows read back are checked
  // as strictly as a user's input. Throws io::OutputBusy, io::TableMismatch, io::TableDamaged
  // (all naming the file), std::runtime_error when the file cannot be written. confined: a
  // journal of points whose forward runs the confined prism too (invert rows with a confined
  // strength) keeps its strength, standard error and CV in three more columns.
  RunJournal(const std::string& path, RunKind kind, const std::string& problem, bool restart,
             bool confined = false);
  RunJournal(const RunJournal&) = delete;
  RunJournal& operator=(const RunJournal&) = delete;

  const std::string& path() const { return table_.path(); }
  std::size_t rows() const;  // runs in the journal
  int reused() const;        // runs answered from the journal since it was opened
  int ran() const;           // runs made and appended since it was opened
  std::size_t resumed() const { return resumed_; }  // rows the journal held when opened

  // Throws std::runtime_error naming the file when a run could not be appended (the disk is
  // full, the directory gone): the run itself is kept in memory, so the command can go on.
  void check_written() const;

  // RunKind::Point: an executor that answers the points of each batch the journal holds and
  // hands the others to inner, appending each as it finishes. The journal must outlive it.
  BatchExecutor executor(BatchExecutor inner);
  // RunKind::Scene: a SceneRunner that answers a run the journal holds, else runs it
  // (forward.run_scene) and appends it. Thread-safe. The journal must outlive it.
  SceneRunner runner();

 private:
  // A point's bits (sigma_n^b, sigma_s^b, mu_b) and the tests asked for.
  using PointKey = std::tuple<std::uint64_t, std::uint64_t, std::uint64_t, bool, bool>;
  struct PointRun {
    Strengths strengths;
    double wall_s = 0;
  };
  void load();
  std::optional<PointRun> find_point(const PointKey& key);
  // Appends a finished run; a write that fails is kept in write_error_ and thrown after the
  // batch, never from inside a worker thread.
  void append_point(const PointKey& key, const Point& p, const Strengths& s, double wall_s);
  SceneRun run_scene(const DemForward& forward, SceneKind scene, const Point& p,
                     const SceneEdit& edit);

  RunKind kind_;
  bool confined_ = false;
  io::OutputLock lock_;  // taken before the file is read, held until the journal is closed
  io::TableFile table_;
  std::size_t resumed_ = 0;
  mutable std::mutex mutex_;  // guards everything below and table_'s appends
  std::map<PointKey, PointRun> points_;
  std::map<std::string, SceneRun> scenes_;  // by the run's resolved configuration
  int reused_ = 0, ran_ = 0;
  std::string write_error_;
};

// The problem a journal belongs to, as the text its fingerprint is taken of. invert: the
// resolved scenes of the forward, the calibration (constraint, bounds, posterior), every pair
// and every option that steers the runs (not the threads); validate: the resolved scenes, the
// calibration with the command's flags (the fitted point, targets, variants) and the fresh
// seeds' offset.
std::string invert_problem(const CalibrationConfig& c, const DemForward& forward,
                           const std::vector<MeasuredPair>& pairs, const InvertOptions& o,
                           bool posterior);
std::string validate_problem(const CalibrationConfig& c, const DemForward& forward,
                             long long seed_offset);

// The journal's progress line: "journal J.h5: resumed N finished runs" (or "new journal").
std::string journal_opened_line(const RunJournal& j);
// "journal J.h5: R runs reused, M run (T in the journal)": what the command says at its end, and
// what the tests read.
std::string journal_summary_line(const RunJournal& j);

}  // namespace cal
