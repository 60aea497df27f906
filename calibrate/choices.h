// The closed sets of a calibration as enums: the constraint, the start of the optimiser and the
// verdict (the status of a calibration, the stop of the scaling method). They are named only at
// the edges (the calibration file's Choice rows, command-line flags, JSON and text), as
// dem::SectionRule is; inside calibrate/ the enums decide.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace cal {

// constraint.fix: the unknown fixed at constraint.value (docs/model.md 9). Auto is made concrete
// from the scenes' packings by resolve_constraint().
enum class Fix { Auto, Alpha, MuB, None };
inline constexpr std::array<std::string_view, 4> kFixNames{"auto", "alpha", "mu_b", "none"};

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
std::string to_string(Fix f);
std::string to_string(StartRule s);
std::string to_string(Verdict v);

// The value of a name; nullopt for another.
std::optional<Fix> parse_fix(std::string_view name);
std::optional<StartRule> parse_start(std::string_view name);

// The parameter a constraint fixes ("alpha", "mu_b"; "" for Auto and None).
std::string fixed_parameter(Fix f);

}  // namespace cal
