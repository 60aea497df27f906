// The calibration journal: every forward evaluation as one row of a crash-safe HDF5 table
// (io::TableFile), so an interrupted calibration resumes where it stopped (Objective::preload
// with the rows read back), plus the final result written into the same file.
//
// Numbers are stored as float64 (bit-exact, so a point read back is the same cache key and
// the same unit-box coordinates: nothing runs twice after a resume). The file belongs to one
// calibration problem, identified by its fingerprint (a hash of the resolved problem: base
// run configurations, free parameters and bounds, targets); a file of another problem is
// refused (io::TableMismatch) unless restart discards it. Every row read back is checked
// (calibrate/workflow/journal_check.h) and a damaged file is refused (io::TableDamaged).
//
// File layout: root attributes fingerprint, kind = "calibration journal"; root text datasets
// given by the caller (the resolved problem); /journal/<column>; after finish(), /result with
// string attributes, text datasets and float64 arrays.
#pragma once

#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "calibrate/problem/objective.h"
#include "calibrate/problem/parameters.h"
#include "io/output_lock.h"
#include "io/table_file.h"

namespace cal {

struct CalibrationConfig;

// FNV-1a 64-bit hash of text as 16 hex digits: stable across platforms and runs.
std::string fingerprint_of(const std::string& text);

// What finish() writes into /result.
struct ResultRecord {
  std::map<std::string, std::string> attributes;  // e.g. feasible = "true", method
  std::map<std::string, std::string> texts;       // e.g. result_json, result_toml
  struct Array {
    std::vector<double> values;
    std::vector<unsigned long long> dims;  // empty: 1-D
  };
  std::map<std::string, Array> arrays;  // e.g. jacobian (m x k), parameter_sigma
};

class JournalFile {
 public:
  // The journal's table layout for a problem (its columns depend on the free parameters and
  // the targets).
  static io::TableSpec spec(const ParameterSpace& space, const Targets& targets,
                            const std::string& fingerprint,
                            std::map<std::string, std::string> texts);

  // Resumes path when it holds the same problem, creates it when absent; restart discards an
  // existing file. Throws io::OutputBusy while another process has the journal open. Throws
  // io::TableMismatch for a file of another problem, io::TableDamaged (naming the row and the
  // column) for one that fails its checksums or check_journal_rows.
  JournalFile(const std::string& path, const ParameterSpace& space, const Targets& targets,
              const std::string& fingerprint, std::map<std::string, std::string> texts,
              bool restart);

  const std::string& path() const { return table_.path(); }
  std::size_t rows() const;

  // The rows as evaluations, in journal order: what Objective::preload takes.
  std::vector<Evaluation> evaluations() const;
  // Phases ("start", "search", "sensitivity") and elapsed times [s] of the rows.
  std::vector<std::string> phases() const;
  std::vector<double> elapsed() const;

  // Tags the rows appended from now on.
  void set_phase(const std::string& phase);
  // Appends one evaluation (thread-safe); elapsed_s is the calibration's clock.
  void append(const Evaluation& e, double elapsed_s);

  // Rewrites the file atomically as the journal plus /result.
  void finish(const ResultRecord& result);

 private:
  mutable std::mutex mutex_;
  io::OutputLock lock_;  // taken before the file is read, held until the journal is closed
  io::TableFile table_;
  std::vector<std::string> free_names_, target_names_;
  bool confined_ = false;  // the sigma_confined_MPa column (a sigma_confined target)
  std::string phase_ = "search";
};

// Reads /result of a calibration file: its text datasets (result_toml, result_json, ...).
// Throws std::runtime_error naming the path when it is not a finished calibration file.
std::map<std::string, std::string> read_result_texts(const std::string& path);

// The calibration a finished calibration file holds (/result/result_toml, with its [fitted]
// section): what `icedem validate RESULT.h5` reruns. Throws io::ConfigError naming the path (and
// line and column in result_toml) for anything it cannot read.
CalibrationConfig read_result_calibration(const std::string& path);

}  // namespace cal
