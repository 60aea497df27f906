// The calibration's parameter space: which bond parameters are free, their bounds and scaling,
// and the map between the optimiser's unit box [0,1]^k and physical values. Every method sees
// the same well-conditioned box (a log map for strengths spanning decades, linear otherwise),
// so no method needs its own scaling. MPa here, because targets and input files are in MPa;
// the DEM adapter converts to SI in one place. Independent of the DEM.
#pragma once

#include <limits>
#include <map>
#include <string>
#include <vector>

#include "calibrate/problem/choices.h"

namespace cal {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A complete set of bond parameters: what the forward model needs, and the cache key.
struct Point {
  double sigma_n_MPa = kNaN;  // bond tensile strength sigma_n^b [MPa]
  double sigma_s_MPa = kNaN;  // bond shear strength sigma_s^b [MPa]
  double mu_b = kNaN;         // bond friction coefficient, Eq. 3 [-]
  double alpha() const { return sigma_s_MPa / sigma_n_MPa; }  // sigma_s^b / sigma_n^b [-]
  bool operator==(const Point&) const = default;
};

// The value of parameter q at a full point.
double value_of(const Point& p, Param q);

// Value a parameter takes when the space does not list it (Table 1, docs/model.md 6):
// sigma_n^b = 0.74 MPa, alpha = 0.5, mu_b = 0. A missing sigma_s follows sigma_n through alpha.
double reference_value(Param q);

struct ParamSpec {
  Param param = Param::SigmaN;
  double lower = 0, upper = 1;  // bounds of a free parameter, in its own unit
  double initial = 0.5;         // start of a free parameter, inside [lower, upper]
  bool log_scale = false;       // unit box maps to log(value); needs lower > 0
  bool fixed = false;
  double value = kNaN;  // the value of a fixed parameter
};

class ParameterSpace {
 public:
  ParameterSpace() = default;
  explicit ParameterSpace(std::vector<ParamSpec> specs);

  // Parameters unique, bounds ordered and finite, initial inside, log needs lower > 0,
  // sigma_s_MPa and alpha not both given (either defines the shear strength).
  void validate() const;  // throws std::invalid_argument saying what is wrong

  const std::vector<ParamSpec>& specs() const { return specs_; }
  int dim() const { return static_cast<int>(free_.size()); }  // k, free parameters
  const ParamSpec& free_spec(int i) const { return specs_[free_[i]]; }
  std::vector<Param> free_params() const;
  std::vector<std::string> free_names() const;  // for output: the unit box's columns
  bool is_free(Param q) const;
  int free_index(Param q) const;  // its coordinate in the unit box; -1 when fixed or absent

  // Free parameter i: unit coordinate <-> physical value, and d value / d u (chain rule for
  // Jacobians in physical units). Unit coordinates are clamped into [0, 1].
  double to_physical(int i, double u) const;
  double to_unit(int i, double value) const;
  double dphysical_du(int i, double u) const;

  std::vector<double> initial_unit() const;
  std::vector<double> clamp(std::vector<double> u) const;  // into [0,1]^k
  std::vector<double> to_unit(const Point& p) const;       // free coordinates of a full point

  // The full point {sigma_n, sigma_s, mu_b} for unit coordinates u (clamped), and the same
  // point under all four names (alpha included).
  Point resolve(const std::vector<double>& u) const;
  static std::map<std::string, double> named(const Point& p);

 private:
  std::vector<ParamSpec> specs_;
  std::vector<int> free_;  // indices into specs_ of the free parameters, in spec order
};

}  // namespace cal
