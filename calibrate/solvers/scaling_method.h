// The physics-aware start and the "scaling" method (docs/model.md 9). With stiffness fixed, scaling
// both bond strengths by s scales every force at failure by s, so sigma_c / sigma_n^b and
// sigma_f / sigma_n^b depend only on the shape of the bond law, (alpha, mu_b). With one shape
// parameter t free (mu_b with alpha fixed, or alpha with mu_b fixed) the ratio sigma_c / sigma_f
// is a function of t alone (a 1-D root find), and sigma_n^b then follows from either strength
// by a division. The kernel honours the law only up to loading-rate effects (a few per cent
// between sigma_n^b = 0.25 and 0.74 MPa at the default speeds), so the two steps are solved
// together, as a quasi-Newton iteration in (log sigma_n^b, t):
//
//   g = (log sigma_c / target_c, log sigma_f / target_f),  J = [[1, dg_c/dt], [1, dg_f/dt]].
//
// The log sigma_n^b column is the scaling law itself (exactly 1); the t column is a secant
// estimate from the points run so far (steps below secant_min_step of the box are too small to
// see through the lattice's 1-2 % jumps and are not used), or, before there is one, the
// paper's Eqs. 12-13 (t = mu_b) or a probe step (t = alpha). A bracket on the ratio residual
// keeps the root find safe; a ratio beyond reach at a bound of t is reported as unreachable,
// with the nearest reachable point (t at the bound, sigma_n^b balancing both errors).
//
// The paper's relations (Ji et al. 2016, alpha = 1) serve only as the first guess:
//   Eq. 12  sigma_c / sigma_f = 6.59 mu_b + 1.57
//   Eq. 13  sigma_c / sigma_b = 13.27 mu_b + 3.19
//   Eq. 14  sigma_f = 2.03 sigma_b
// This model's own relations differ (docs/calibration.md); the iteration corrects the guess.
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "calibrate/problem/choices.h"
#include "calibrate/problem/method_defaults.h"
#include "calibrate/problem/objective.h"
#include "calibrate/problem/parameters.h"

namespace cal {

// Targets as a (sigma_c, sigma_f) pair where they define one: c and f, c and ratio, f and
// ratio. nullopt otherwise.
struct StrengthPair {
  double sigma_c_MPa, sigma_f_MPa;
};
std::optional<StrengthPair> strength_pair(const Targets& t);

// The paper's Eqs. 12-14 inverted for the targets, clamped into the bounds (no run). Free
// parameters the equations do not speak to keep their initial values.
Point paper_first_guess(const ParameterSpace& space, const Targets& targets);

// Can the scaling method solve this problem? Free parameters: sigma_n_MPa and/or one of mu_b,
// alpha; targets: enough to fix them (see scaling_solve). Sets *why when not.
bool scaling_applicable(const ParameterSpace& space, const Targets& targets, std::string* why);

struct ScalingOptions {
  // Forward points (each a compression and bending pair); the defaults are a calibration's.
  int max_evaluations = method_defaults::kMaxEvaluations;
  // Converged when every weighted relative residual is below this.
  double rel_tolerance = method_defaults::kRelTolerance;
  // Shortest unit-box step in t that estimates a slope.
  double secant_min_step = method_defaults::kSecantMinStep;
  double probe_step = 0.1;  // unit-box step in t when no slope is known (alpha)
  bool paper_guess = true;  // start from Eqs. 12-14; false: from the space's initial
  // A bracket on the shape residual narrower than this (unit box of t) whose two ends both
  // miss the target by more than the tolerance allows (the ratio by more than 2 x tol, which
  // sigma_n^b cannot split into two errors below tol) is a step of the lattice's cascade, not
  // a root: the iteration stops there (stop_reason "discontinuous") instead of crossing it
  // until the budget is spent.
  double bracket_min_width = 1e-3;
  // A start from a response table (`--table`, calibrate/workflow/response_table.h): the first
  // guess in place of Eqs. 12-14 or the initial values, and the table's slopes of log sigma_c and
  // log sigma_f in t, used until a secant exists (in place of Eqs. 12-13 or the probe step).
  std::optional<Point> first_guess;
  std::function<std::array<double, 2>(double t)> prior_log_slopes;
};

// The quantity the shape parameter t moves: the ratio sigma_c / sigma_f with both strengths as
// targets, else the one target. The name is the JSON's.
enum class ShapeQuantity { Ratio, SigmaC, SigmaF };
inline constexpr std::array<std::string_view, 3> kShapeQuantityNames{"ratio", "sigma_c", "sigma_f"};
std::string to_string(ShapeQuantity q);

// A jump of the shape residual across its target (a cascade step), as the iteration saw it:
// the two closest points on either side.
struct ShapeStep {
  Param parameter = Param::MuB;                       // MuB | Alpha
  double below_t = kNaN, above_t = kNaN;              // t of the two bracket ends
  double below_value = kNaN, above_value = kNaN;      // the shape quantity there (the ratio
                                                      // sigma_c / sigma_f, or the one strength)
  double below_sigma_n = kNaN, above_sigma_n = kNaN;  // [MPa]
  double target = kNaN;                               // the shape quantity's target
  ShapeQuantity quantity = ShapeQuantity::Ratio;
};

struct ScalingResult {
  bool converged = false;
  bool reachable = true;  // false: the ratio lies beyond what t reaches within its bounds
  // Converged, MaxEvaluations, Unreachable, Discontinuous, Failed or Stalled.
  Verdict stop_reason = Verdict::Failed;
  std::string reason;  // a sentence for people (why unreachable, what is nearest)
  Point first_guess;
  std::optional<Evaluation> best;  // the objective's best point
  int runs = 0;                    // forward runs made
  std::optional<ShapeStep> step;   // set with stop_reason Discontinuous
};

// Called after each iteration's evaluation (progress lines).
using ScalingProgress = std::function<void(const Evaluation&, const std::string& note)>;

// Runs the iteration on objective (its cache, journal and a budget of
// options.max_evaluations more distinct points). Throws std::invalid_argument when
// !scaling_applicable.
ScalingResult scaling_solve(Objective& objective, const ScalingOptions& options,
                            const ScalingProgress& progress = {});

}  // namespace cal
