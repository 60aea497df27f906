// An analytic stand-in for the DEM forward model, for the inversion and response-table tests:
// homogeneous of degree 0.97 in sigma_n^b (docs/model.md 9, with a small rate effect so that a
// polish has something to correct), sigma_c = sn^0.97 (3.2 + 13 mu_b) g(alpha),
// sigma_f = 2 sn^0.97 h(alpha): the ratio rises with mu_b and with alpha.
#pragma once

#include <cmath>

#include "calibrate/problem/objective.h"

namespace testing_forward {

inline cal::Strengths analytic(const cal::Point& p) {
  cal::Strengths s;
  s.ok = true;
  const double k = std::pow(p.sigma_n_MPa, 0.97);
  s.sigma_c_MPa = k * (3.2 + 13 * p.mu_b) * (0.6 + 0.4 * p.alpha() / (0.5 + p.alpha()));
  s.sigma_f_MPa = 2.0 * k * (0.8 + 0.2 * std::exp(-p.alpha()));
  return s;
}

}  // namespace testing_forward
