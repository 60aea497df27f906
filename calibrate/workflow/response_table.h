// The response table of a pair of scenes: the ratio curve, measured once. At fixed (alpha, mu_b)
// both strengths scale with sigma_n^b (docs/model.md 9), so sigma_c / sigma_n^b, sigma_f /
// sigma_n^b and their ratio are functions of the one free shape parameter t (mu_b with alpha
// fixed, or alpha with mu_b fixed). A table of them over a grid of t, run at one reference
// sigma_n^b, answers any (sigma_c, sigma_f) pair without a run: t from the ratio by
// interpolation, then sigma_n^b by division. `icedem invert` builds one in memory; `icedem table`
// stores one (calibrate/workflow/response_table_file.h) for `invert --table` and
// `calibrate --table` to start at the answer or to answer without runs.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "calibrate/problem/objective.h"
#include "calibrate/problem/parameters.h"
#include "io/json.h"

namespace cal {

// The grid a table is run over: t linear for mu_b, logarithmic for alpha.
struct TableGrid {
  Param shape = Param::MuB;         // tabulated: MuB (alpha fixed) | Alpha (mu_b fixed)
  double fixed_value = 1.0;         // the other parameter's value
  double lower = 0.0, upper = 1.0;  // range in t (alpha: > 0)
  int points = 6;                   // forward pairs in the table, in [2, 100]

  void validate() const;  // throws std::invalid_argument saying what is wrong
  std::vector<double> values() const;
  Param fixed() const { return shape == Param::MuB ? Param::Alpha : Param::MuB; }
  // The bond parameters at (sigma_n^b [MPa], t).
  Point point_at(double sigma_n_MPa, double t) const;
};

struct ResponseTable {
  TableGrid grid;                        // as requested; the points whose runs failed are dropped
  double sigma_n_ref = kNaN;             // [MPa] where the table was run
  int realizations = 1;                  // samples per forward pair (ensemble means)
  std::uint64_t seed_c = 0, seed_f = 0;  // first seed of each scene's samples
  std::string fingerprint;               // of the scenes' resolved run configurations ("" = none)
  // Per successful grid point, t ascending: the dimensionless strengths, the standard errors of
  // the ensemble means (NaN for single runs), and the ratio sigma_c / sigma_f.
  std::vector<double> t;
  std::vector<double> c_over_sn, c_over_sn_sem, f_over_sn, f_over_sn_sem, ratio;
};

// One line per forward pair of the table as it ends (from worker threads, one at a time).
using TableLog = std::function<void(const std::string&)>;

// Runs the grid at sigma_n_ref as one batch through executor (threads points side by side) and
// keeps the successful points; throws std::runtime_error when fewer than two succeed. The
// caller fills realizations, seeds and fingerprint (the forward's).
ResponseTable build_response_table(const BatchExecutor& executor, const TableGrid& grid,
                                   double sigma_n_ref, int threads, const TableLog& log = {});

// The table's answer for a (sigma_c, sigma_f) pair: t from the ratio, then sigma_n^b balancing
// both strengths' errors (exact for both when the ratio matches). Where the ratio curve is not
// monotone several segments bracket the ratio; the answer is the first root (lowest t) whose
// sigma_n^b lies in [sigma_n_lower, sigma_n_upper], the others are listed. Infeasible: a ratio
// outside the table (t at the grid point of the nearest ratio), or reached only where sigma_n^b
// leaves its bounds (t at the first root, sigma_n^b clamped).
struct TableAnswer {
  bool feasible = false;
  bool sigma_n_out_of_bounds = false;  // infeasible although a root exists
  double t = kNaN, sigma_n_MPa = kNaN;
  Point point;
  std::vector<double> roots;                      // every t where the table's ratio is the pair's
  double ratio_lower = kNaN, ratio_upper = kNaN;  // the ratios the table reaches
};
TableAnswer table_answer(const ResponseTable& table, double sigma_c_MPa, double sigma_f_MPa,
                         double sigma_n_lower, double sigma_n_upper);

// The relative standard errors of the table's sigma_c and sigma_f at t (interpolated; NaN for a
// table of single runs).
std::array<double, 2> table_relative_sems(const ResponseTable& table, double t);

// The table's slopes at t: d log(sigma_c) / dt and d log(sigma_f) / dt over the segment holding t.
std::array<double, 2> table_log_slopes(const ResponseTable& table, double t);

// The table's grid points whose runs failed, as a note for infeasible answers ("" = none).
std::string failed_points_note(const ResponseTable& table);

// The table as JSON: parameter, fixed, fixed_value, range, points, sigma_n_ref_MPa,
// realizations, seeds, fingerprint, t, sigma_c_over_sigma_n (and _sem), sigma_f_over_sigma_n
// (and _sem), ratio.
io::Json response_table_json(const ResponseTable& table);
// People's lines: the grid, the provenance and one line per point.
std::string response_table_text(const ResponseTable& table);

}  // namespace cal
