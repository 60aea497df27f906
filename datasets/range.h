// Validity ranges of the published relations and the one check that enforces them, so that every
// refusal names the variable (with its unit), the value and the range in the same words.
#pragma once

#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace datasets {

// An interval of one input variable; either end may be open or infinite.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;

  bool contains(double x) const;
  // For example "-22.9 <= temperature_C <= -0.5" or "strain_rate_1_s > 0".
  std::string describe(std::string_view variable) const;
};

// A value as messages print it ("%g": -22.9, 0.001, 1e-07).
std::string format_value(double v);

// How a relation treats an input outside the range its authors fitted it over.
struct RangePolicy {
  bool extrapolate = false;                   // false: refuse; true: compute and record it
  std::vector<std::string>* notes = nullptr;  // where extrapolations are recorded, if anywhere
};

// Throws RangeError if x is outside `domain` (always) or outside `valid` (unless
// policy.extrapolate); an extrapolated input is recorded in *policy.notes. `relation` names the
// source, for the message. A NaN is outside every range.
void check_input(std::string_view variable, double x, const Range& valid, const Range& domain,
                 std::string_view relation, const RangePolicy& policy);

}  // namespace datasets
