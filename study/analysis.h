// Analysis of a sweep table against the paper's parametric study (Ji et al. 2016, section
// "Parametric study"; docs/model.md 7 and 9):
//   Eq. 12  sigma_c / sigma_f = a mu_b + b      at sigma_n^b = sigma_s^b (paper: 6.59, 1.57)
//   Eq. 13  sigma_c / sigma_b = c mu_b + d      (paper: 13.27, 3.19); as in the paper's Fig. 15,
//           the slope of sigma_c against sigma_b = sigma_n^b = sigma_s^b is fitted per mu_b
//           (through the origin), then the slopes against mu_b
//   Eq. 14  sigma_f = e sigma_b                  through the origin, all mu_b (paper: 2.03)
// the range of sigma_c / sigma_f over the grid at each mu_b (Fig. 10c: 1.2 to 2.1 at mu_b = 0),
// the ratio on the diagonal sigma_n^b = sigma_s^b (paper: about 2.6 at mu_b = 0.2 and 3.5 at
// 0.3), and the scaling law (docs/model.md 9): runs that differ only by a common factor s on both
// strengths (same alpha = sigma_s^b / sigma_n^b, same mu_b, same other axes) should share
// sigma / sigma_n^b.
//
// Only runs with status "ok" enter; a ratio needs both scenes of one parameter point. Strengths
// in MPa, as in the table. r2 is 1 - SS_res / SS_tot with SS_tot about the mean, also for the
// fits through the origin, so that it compares with the line fits (it can be negative).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "io/table_file.h"

namespace study {

namespace paper {
constexpr double kEq12Slope = 6.59, kEq12Intercept = 1.57;
constexpr double kEq13Slope = 13.27, kEq13Intercept = 3.19;
constexpr double kEq14Slope = 2.03;
constexpr double kRatioMinMu0 = 1.2, kRatioMaxMu0 = 2.1;  // Fig. 10c
constexpr double kDiagonalRatioMu02 = 2.6, kDiagonalRatioMu03 = 3.5;
}  // namespace paper

// A value that could not be computed (too few data); written as null in JSON.
constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();

struct LinearFit {
  double slope = kUnset, intercept = kUnset, r2 = kUnset;
  std::size_t n = 0;
};
// Least squares y = slope x + intercept; NaN with fewer than two distinct x.
LinearFit fit_line(const std::vector<double>& x, const std::vector<double>& y);
// Least squares y = slope x (intercept 0); NaN without a non-zero x.
LinearFit fit_proportional(const std::vector<double>& x, const std::vector<double>& y);

// One row of a sweep table, as the analysis needs it.
struct SweepRow {
  std::int64_t point = 0;
  std::string scene;                          // "compression" | "bending"
  double sigma_n = kUnset, sigma_s = kUnset;  // bond strengths [MPa]
  double mu_b = kUnset;                       // bond friction [-]
  double sigma = kUnset;                      // sigma_c or sigma_f [MPa]
  std::string status;                         // "ok" or the failure
  std::string others;                         // values of the other axes: a group key
  bool contact_lost = false;                  // the tool lost contact before any break
};
// Throws std::runtime_error naming the file when it is not a sweep table.
std::vector<SweepRow> sweep_rows(const io::TableFile& table);

struct RatioStats {  // sigma_c / sigma_f over the points of one mu_b
  double mu_b = kUnset;
  std::size_t n = 0;
  double min = kUnset, max = kUnset, mean = kUnset;
};

struct MuFit {
  double mu_b = kUnset;
  LinearFit fit;
};

// Runs of one scene related by a common strength factor s.
struct ScalingGroup {
  std::string scene;
  double alpha = kUnset, mu_b = kUnset;  // sigma_s^b / sigma_n^b, bond friction
  std::string others;
  std::vector<double> sigma_n;     // [MPa], ascending
  std::vector<double> normalised;  // sigma / sigma_n^b [-]
  double spread = kUnset;          // (max - min) / mean of normalised [-]
};

struct ScalingCheck {
  std::string scene;
  std::size_t groups = 0;  // groups with at least two strengths
  double max_spread = kUnset, median_spread = kUnset;
  ScalingGroup worst;
};

struct Analysis {
  std::size_t runs = 0, ok = 0, failed = 0;  // rows, rows "ok", rows not "ok"
  // "ok" rows whose loading tool lost contact before any bond broke (contact_lost_step >= 0):
  // their peak is a re-contact artefact, so they are left out of every fit and range below.
  std::size_t contact_lost = 0;
  std::size_t pairs = 0;  // points with both scenes ok
  LinearFit eq12, eq13, eq14;
  std::vector<MuFit> eq13_per_mu;          // sigma_c = k sigma_b at each mu_b
  std::vector<MuFit> eq14_per_mu;          // sigma_f = e sigma_b at each mu_b
  std::vector<RatioStats> ratio_grid;      // every point, by mu_b
  std::vector<RatioStats> ratio_diagonal;  // sigma_n^b = sigma_s^b, by mu_b
  std::vector<ScalingCheck> scaling;       // per scene
};

Analysis analyze(const std::vector<SweepRow>& rows);

// The stats of the mu_b nearest to mu (within 1e-9), or nullptr.
const RatioStats* at_mu(const std::vector<RatioStats>& v, double mu);

}  // namespace study
