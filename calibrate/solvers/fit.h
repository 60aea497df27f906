// Calibration by name: options, the identifiability check made before any run (docs/model.md 9: two
// targets cannot fix three unknowns), dispatch to the NLopt or Ceres adapter, and the result
// with the sensitivity at the best point (Jacobian, singular values, Gauss-Newton uncertainty).
// The problem (Objective: forward, parameter space, targets, cache) is apart from the options.
#pragma once

#include <Eigen/Core>
#include <array>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "calibrate/problem/choices.h"
#include "calibrate/problem/method_defaults.h"
#include "calibrate/problem/objective.h"
#include "calibrate/problem/parameters.h"
#include "calibrate/solvers/sensitivity.h"

namespace cal {

struct FitOptions {
  // bobyqa, cobyla, sbplx, neldermead (NLopt local); direct-l, crs2, isres, esch (NLopt
  // global, then a bobyqa polish from the global best); multistart (a Latin-hypercube
  // population as one batch, global_share of the budget, then bobyqa from its best members in
  // turn); ceres-lm (Levenberg-Marquardt on
  // difference Jacobians); ceres-surrogate (LM steps on a fitted linear model, fewer runs).
  // The defaults are a calibration's (calibrate/problem/method_defaults.h). Method::Scaling is
  // run_calibration's, not fit()'s.
  Method method = Method::Bobyqa;
  // Distinct points visited (forward runs + reused journal points).
  int max_evaluations = method_defaults::kMaxEvaluations;
  double rel_tolerance = method_defaults::kRelTolerance;  // converged: every |r_i| below this
  // Central-difference step in the unit box. A DEM's response jumps at each bond break, so
  // the step must straddle many jumps (Ceres' default 1e-6 relative step sees only plateaus).
  double fd_step = method_defaults::kFdStep;
  int threads = method_defaults::kThreads;  // forward runs side by side (stencils, sensitivity)
  unsigned seed = method_defaults::kSeed;   // stochastic global methods (crs2, isres, esch)

  double initial_step = method_defaults::kInitialStep;  // local NLopt methods' first step
  double global_share = method_defaults::kGlobalShare;  // global methods: share before polish
  int restarts = method_defaults::kRestarts;   // local NLopt methods: restarts after a natural stop
  double scatter = method_defaults::kScatter;  // relative 1-sigma of the targets, for sigma
  bool sensitivity = true;  // Jacobian at the best point (up to 2k runs beyond the budget)
  // How the sensitivity is measured: ScalingLaw needs choose_stencil() to allow it, Auto takes
  // it where it does (the law's sigma_n^b column holds only for a forward that honours the law:
  // the DEM, docs/model.md 9).
  SensitivityStencil stencil = SensitivityStencil::Central;
  bool allow_underdetermined = false;  // run even when the identifiability check fails

  void validate() const;  // throws std::invalid_argument saying what is wrong
};

// The names of the methods fit() accepts (every Method but Scaling), for messages and lists.
const std::vector<std::string>& fit_methods();

// Can the targets fix the free parameters? Counts independent targets (the ratio adds none
// when both strengths are targets) against free parameters and applies docs/model.md 9: the ratio
// does not depend on sigma_n^b. The report says which unknowns the data determine.
bool identifiable(const ParameterSpace& space, const Targets& targets);
std::string identifiability_report(const ParameterSpace& space, const Targets& targets);

// Why a search ended. The verdict (calibration status, restarts) reads this; the words, with the
// stages of a composite method and the library's own code, are kept apart for people.
enum class FitStop {
  Converged,         // every residual within tolerance
  MaxEvaluations,    // the budget of distinct points spent
  AllFailed,         // every forward run failed
  Forced,            // NLopt's forced stop, none of ours
  Stalled,           // the method ended on its own: step or change below its tolerance, no progress
  Other,             // another end the library reported (an error, a result code)
  NotIdentifiable,   // no run made
  NoFreeParameters,  // one evaluation
  StartOnly          // sensitivity_at_start(): the start point, no search
};
inline constexpr std::array<std::string_view, 9> kFitStopNames{
    "converged", "max_evaluations",  "every forward run failed", "forced stop", "stalled",
    "other",     "not identifiable", "no free parameters",       "start only"};
std::string to_string(FitStop s);

// A stop and its words (e.g. "direct-l: max_evaluations; bobyqa polish: xtol").
struct Stop {
  FitStop kind = FitStop::Other;
  std::string text;
  Stop() = default;
  explicit Stop(FitStop k) : kind(k), text(to_string(k)) {}
  Stop(FitStop k, std::string t) : kind(k), text(std::move(t)) {}
};

struct FitResult {
  bool converged = false;  // every residual within rel_tolerance at the best point
  bool identifiable = true;
  Method method = Method::Bobyqa;
  FitStop stop = FitStop::Other;
  std::string stop_reason;      // the stop in words, for the text
  std::string identifiability;  // identifiability_report(), plus the numerical rank after the fit

  std::vector<std::string> free_names;       // order of the unit box, Jacobian columns, sigma
  std::map<std::string, double> parameters;  // best point: sigma_n_MPa, sigma_s_MPa, alpha, mu_b
  Point point;                               // the same, as the forward model sees it
  std::vector<double> unit;                  // the best point in the unit box
  Strengths strengths;                       // at the best point
  std::vector<std::string> residual_names;   // sigma_c, sigma_f, ratio (those targeted)
  std::vector<double> residuals;
  double cost = kNaN;  // 0.5 sum r_i^2

  int evaluations = 0;  // forward runs actually made (sensitivity included)
  int cache_hits = 0;
  int failures = 0;  // forward runs that failed (rejected points)
  double wall_s = 0;

  // The stencil of the sensitivity below, Central or ScalingLaw (its sigma_n^b column is the
  // law's, calibrate/solvers/sensitivity.h).
  SensitivityStencil stencil = SensitivityStencil::Central;

  // Sensitivity at the best point by central differences (fd_step), cached points reused.
  Eigen::MatrixXd jacobian;           // m x k, d r_i / d u_j (unit box)
  Eigen::MatrixXd jacobian_physical;  // m x k, d r_i / d p_j (p_j in its own unit)
  Eigen::VectorXd singular_values;    // of the unit-box Jacobian
  double condition_number = kNaN;     // s_max / s_min of the unit-box Jacobian (inf if singular)
  // 1-sigma of each free parameter (physical units) from Cov = s^2 (J0^T J0)^-1, J0 the
  // physical Jacobian of the unweighted relative errors, s = FitOptions::scatter; infinite
  // when the Jacobian is rank deficient.
  std::vector<double> parameter_sigma;

  std::vector<Evaluation> history;  // every point visited in this fit, by index
};

// Throws std::invalid_argument when the options, the space or the targets are invalid; an
// unidentifiable problem returns at once with identifiable = false and no run made (unless
// allow_underdetermined). Sets the objective's budget to max_evaluations.
FitResult fit(Objective& objective, const FitOptions& options);

// No search: the start of the objective's space (initial_unit(), a cache hit where the point
// was run) as the result, with its sensitivity when options.sensitivity (Jacobian, singular
// values, Gauss-Newton uncertainty; the stencil's runs are beyond any budget). Checks as fit().
FitResult sensitivity_at_start(Objective& objective, const FitOptions& options);

}  // namespace cal
