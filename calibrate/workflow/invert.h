// Batch inversion: many measured (sigma_c, sigma_f) pairs, each to bond parameters, sharing the
// forward runs. With one shape parameter t fixed by a constraint (mu_b with alpha fixed, or
// alpha with mu_b fixed) the scaling law (docs/model.md 9) makes sigma_c / sigma_n^b,
// sigma_f / sigma_n^b and their ratio functions of t alone, so a 1-D table over t from a few
// forward pairs at one reference sigma_n^b is a surrogate for every pair: t from the ratio by
// interpolation, then sigma_n^b by division (balancing the two strengths' errors). Each pair is
// then forward-checked (all of them, a subset, or none) and, while outside the tolerance, polished
// by Newton steps whose t slopes come from the table and whose sigma_n^b column is the scaling law;
// that corrects the loading-rate effects the law ignores. On ensembles a check is within the
// tolerance when each error is below max(tolerance, twice the standard error of check minus
// target): the first check of a table answer carries the table's noise and the check's, a
// polished one the check's alone. A pair whose ratio lies outside the table's range (or is reached
// only with sigma_n^b outside its bounds) is infeasible: it gets the nearest reachable point and
// one check, no polish. The forward runs go out in batches (see invert()).
#pragma once

#include <cmath>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "calibrate/dem/ensemble.h"
#include "calibrate/problem/objective.h"
#include "calibrate/problem/parameters.h"
#include "calibrate/workflow/response_table.h"
#include "io/json.h"
#include "io/schema.h"

namespace cal {

struct MeasuredPair {
  std::string id;
  double sigma_c_MPa = kNaN, sigma_f_MPa = kNaN;
  // The confined prism's axial strength (docs/model.md 5.8), NaN when the row gives none: a row
  // with it is calibrated with three targets, nothing fixed (calibrate/workflow/invert_confined.h).
  double sigma_confined_MPa = kNaN;
  int line = 0;  // in the CSV file
  bool confined() const { return std::isfinite(sigma_confined_MPa); }
};

// A CSV with a header naming at least sigma_c_MPa and sigma_f_MPa (and optionally id and
// sigma_confined_MPa, whose cells may be empty; other columns are ignored). Throws
// io::ConfigError naming the file, the column and the line. Every value must lie in its
// column's range (pair_columns(): the calibration targets' ranges).
std::vector<MeasuredPair> read_pairs_csv(const std::string& path);
// The columns the pairs table is read by (section ""), for the reference and the checks.
std::span<const io::Field<MeasuredPair>> pair_columns();

struct InvertOptions {
  Param shape = Param::MuB;         // tabulated: MuB (alpha fixed) | Alpha (mu_b fixed)
  double fixed_value = 1.0;         // the other parameter's value
  double lower = 0.0, upper = 1.0;  // range of the table in t (alpha: > 0, log spaced)
  int table_points = 6;             // forward pairs in the table
  double reference_sigma_n = 0;     // [MPa]; 0 = from the pairs, after one probe pair
  int check = -1;                   // forward checks: -1 every pair, 0 none, n spread pairs
  int polish = 2;                   // Newton corrections per checked pair outside tolerance
  double rel_tolerance = 0.01;
  double sigma_n_lower = 0.01, sigma_n_upper = 50;  // [MPa] clamp of the result
  int threads = 1;  // forward pairs side by side in a batch (the thread executor's)

  void validate() const;   // throws std::invalid_argument saying what is wrong
  TableGrid grid() const;  // the table's grid: shape, fixed_value, lower, upper, table_points
};

struct InvertRow {
  MeasuredPair pair;
  // A row with a confined strength: calibrated with three targets (feasible = every target
  // within the tolerance, checks = the calibration's forward points).
  bool three_targets = false;
  double err_confined = kNaN;
  bool feasible = false;  // the target ratio lies inside the table's range
  std::string reason;
  Point point;           // the inverted (or nearest reachable) parameters
  bool checked = false;  // forward-checked
  bool within_tolerance = false;
  Strengths achieved;                 // of the last (best) check
  double err_c = kNaN, err_f = kNaN;  // relative errors of the check
  // The errors the check allowed (the best check's): the tolerance, or for ensembles twice the
  // standard error of (check - target) when that is larger; see take_check in invert.cpp.
  double allowed_c = kNaN, allowed_f = kNaN;
  // With the checks at fresh seeds (validate_polished_rows): whether the answer agrees with an
  // ensemble at seeds it was not placed by, its first check or, for a polished row, the
  // validation ensemble below.
  bool validated = false;
  std::optional<FreshSeedCheck> validation;  // a polished row's (its strengths, errors, allowances)
  int checks = 0;                            // forward pairs spent on this pair
};

struct InvertCounts {
  int feasible = 0, checked = 0, within_tolerance = 0, validated = 0;  // rows
};

struct InvertReport {
  ResponseTable table;  // built by the inversion, or the stored one it answered from
  std::vector<InvertRow> rows;
  int evaluations = 0;  // forward pairs in all: probe + table + checks (+ validations)
  double wall_s = 0;
  bool fresh_checks = false;  // the checks ran at seeds the table never saw; rows carry validated
  InvertCounts counts() const;
};

using InvertLog = std::function<void(const std::string&)>;

// Throws std::invalid_argument for invalid options. The forward pairs go out in batches: the
// table's points as one, then the checks in rounds (every checked pair's first check, then the
// second of those still polishing, ...); each pair's chain of checks is the same as one after
// the other, so the report does not depend on the executor (threads or MPI ranks, empty =
// thread_executor(forward) with options.threads) or on the order runs finish in.
//
// table: a stored response table (`icedem invert --table`, calibrate/workflow/response_table.h)
// answers in place of the probe and the table's runs (its grid and constraint must be the
// options'); the forward then runs the checks alone (`icedem invert` gives it fresh seeds).
InvertReport invert(const Forward& forward, const std::vector<MeasuredPair>& pairs,
                    const InvertOptions& options, const InvertLog& log = {},
                    const BatchExecutor& executor = {}, const ResponseTable* table = nullptr);

// The checks of a stored ensemble table run at fresh seeds (`icedem invert --table`), so a row
// whose first check is within its allowance is validated by it. A polished row was placed by its
// checks' own runs: each feasible one runs once more through fresh (seeds neither the table nor
// the checks used), as one batch, and is validated when each error lies within max(tolerance,
// 2 sqrt(sem^2 + sem_check^2) / target), the fresh-seed rule of calibrate/dem/ensemble.h with
// the last check as the fit. Sets rep.fresh_checks; adds the runs to rep.evaluations.
void validate_polished_rows(InvertReport& rep, const InvertOptions& o, const BatchExecutor& fresh,
                            const InvertLog& log = {});
// Whether validate_polished_rows runs the row: a feasible table row placed by its checks' runs.
bool needs_validation_run(const InvertRow& row);

// The output CSV: id, targets, feasible, parameters, check results, reason.
std::string fitted_csv(const InvertReport& r);
// The result document (`icedem invert --json`): counts, the table, one entry per row; out: the
// fitted CSV written ("" = none); row_posteriors: per row, its "posterior" entry (--posterior;
// empty: none).
io::Json invert_json(const InvertReport& r, const InvertOptions& o, const std::string& out,
                     const std::vector<io::Json>& row_posteriors = {});
// The text report (`icedem invert`): counts and one line per pair.
std::string invert_report(const InvertReport& r, const InvertOptions& o, const std::string& out);

}  // namespace cal
