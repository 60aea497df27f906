// The closed sets of a calibration as enums: the bond parameters, the constraint, the method, the
// start of the optimiser and the verdict (the status of a calibration, the stop of the scaling
// method). They are named only at the edges (the calibration file's Choice rows, command-line
// flags, JSON and text), as dem::SectionRule is; inside calibrate/ the enums decide.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace cal {

// A bond parameter of the calibration (calibrate/problem/parameters.h): sigma_n^b [MPa],
// sigma_s^b [MPa], alpha = sigma_s^b / sigma_n^b and mu_b (Eq. 3). Its name is the calibration
// file's section, the journal's column and the JSON key.
enum class Param { SigmaN, SigmaS, Alpha, MuB };
inline constexpr std::array<std::string_view, 4> kParamNames{"sigma_n_MPa", "sigma_s_MPa", "alpha",
                                                             "mu_b"};

// constraint.fix: the unknown fixed at constraint.value (docs/model.md 9). Auto is made concrete
// from the scenes' packings by resolve_constraint().
enum class Fix { Auto, Alpha, MuB, None };
inline constexpr std::array<std::string_view, 4> kFixNames{"auto", "alpha", "mu_b", "none"};

// method.name: the scaling method (a root find on the scaling law, Eqs. 12-14) or one of fit()'s
// optimisers: NLopt local (Bobyqa .. NelderMead), NLopt global then a BOBYQA polish (DirectL ..
// Esch), our multistart, and the two Ceres ones (docs/calibration.md compares them).
enum class Method {
  Scaling,
  Bobyqa,
  Cobyla,
  Sbplx,
  NelderMead,
  DirectL,
  Crs2,
  Isres,
  Esch,
  Multistart,
  CeresLm,
  CeresSurrogate
};
inline constexpr std::array<std::string_view, 12> kMethodNames{
    "scaling", "bobyqa", "cobyla", "sbplx",      "neldermead", "direct-l",
    "crs2",    "isres",  "esch",   "multistart", "ceres-lm",   "ceres-surrogate"};

// method.start: the scaling method's first iterations, Eqs. 12-14 without a run, or the
// [parameters] initial values.
enum class StartRule { Scaling, Paper, Initial };
inline constexpr std::array<std::string_view, 3> kStartNames{"scaling", "paper", "initial"};

// How a calibration ended (CalibrationOutcome::status), and how the scaling method stopped
// (ScalingResult::stop_reason, the first six).
enum class Verdict {
  Converged,
  MaxEvaluations,
  Unreachable,
  Discontinuous,
  Failed,
  Stalled,
  NotConverged,
  NotIdentifiable
};
inline constexpr std::array<std::string_view, 8> kVerdictNames{
    "converged", "max_evaluations", "unreachable",   "discontinuous",
    "failed",    "stalled",         "not_converged", "not_identifiable"};

// The names of the files and the JSON.
std::string to_string(Param p);
std::string to_string(Fix f);
std::string to_string(Method m);
std::string to_string(StartRule s);
std::string to_string(Verdict v);

// The value of a name; nullopt for another.
std::optional<Param> parse_param(std::string_view name);
std::optional<Fix> parse_fix(std::string_view name);
std::optional<Method> parse_method(std::string_view name);
std::optional<StartRule> parse_start(std::string_view name);

// The parameter a constraint fixes (alpha, mu_b; nullopt for Auto and None).
std::optional<Param> fixed_parameter(Fix f);

}  // namespace cal
