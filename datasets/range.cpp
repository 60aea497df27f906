#include "datasets/range.h"

#include <cmath>
#include <cstdio>

#include "datasets/errors.h"

namespace datasets {

std::string format_value(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

bool Range::contains(double x) const {
  if (std::isnan(x)) return false;
  const bool above_min = min_open ? x > min : x >= min;
  const bool below_max = max_open ? x < max : x <= max;
  return above_min && below_max;
}

std::string Range::describe(std::string_view variable) const {
  const std::string v(variable);
  const bool has_min = std::isfinite(min);
  const bool has_max = std::isfinite(max);
  const std::string lo = min_open ? " < " : " <= ";
  const std::string hi = max_open ? " < " : " <= ";
  if (has_min && has_max) return format_value(min) + lo + v + hi + format_value(max);
  if (has_min) return v + (min_open ? " > " : " >= ") + format_value(min);
  if (has_max) return v + hi + format_value(max);
  return v + " finite";
}

void check_input(std::string_view variable, double x, const Range& valid, const Range& domain,
                 std::string_view relation, const RangePolicy& policy) {
  const std::string var(variable);
  const std::string rel(relation);
  if (!domain.contains(x)) {
    const std::string range = domain.describe(var);
    throw RangeError(var, x, range,
                     var + " = " + format_value(x) + " is outside the physical domain of " + rel +
                         " (" + range + "); extrapolation cannot help here",
                     false);
  }
  if (valid.contains(x)) return;
  const std::string range = valid.describe(var);
  if (!policy.extrapolate) {
    throw RangeError(var, x, range,
                     var + " = " + format_value(x) + " is outside the valid range of " + rel +
                         " (" + range + "); set the extrapolate flag to compute it anyway",
                     true);
  }
  if (policy.notes) {
    policy.notes->push_back("extrapolated: " + var + " = " + format_value(x) +
                            " is outside the range " + range + " of " + rel);
  }
}

}  // namespace datasets
