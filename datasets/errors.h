// The two ways datasets/ refuses input: a data file that is missing or malformed, and a value
// outside the range where a published relation holds.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

namespace datasets {

// A dataset file is missing, malformed, has an unknown key, or an unknown target was asked for.
// The message names the file, the key and what was expected.
struct DatasetError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// An input lies outside the range of a relation. The message names the variable (with its
// unit), the value and the valid range. overridable = false marks the physical domain (for
// example ice above 0 C), which no extrapolate flag opens.
struct RangeError : std::runtime_error {
  RangeError(std::string variable, double value, std::string range, std::string message,
             bool overridable)
      : std::runtime_error(std::move(message)),
        variable(std::move(variable)),
        value(value),
        range(std::move(range)),
        overridable(overridable) {}
  std::string variable;
  double value;
  std::string range;
  bool overridable;
};

}  // namespace datasets
