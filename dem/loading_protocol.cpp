#include "dem/loading_protocol.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "dem/simulation.h"

namespace dem {

Real unbalanced_force_ratio(const std::vector<Vec3>& force, Real load) {
  if (!(load > 0)) return 0;
  Real sum = 0;
  for (const Vec3& f : force) sum += f.norm();
  return sum / load;
}

Real balanced_speed_factor(Real ratio, Real bound) {
  // A non-finite ratio is a diverging run, which the divergence watch stops: the factor stays
  // positive, since the confining servo divides by it (dem/servo.cpp).
  if (!std::isfinite(ratio)) return 1;
  return ratio > bound ? bound / ratio : 1;
}

Real paced_speed(Real rate_per_period, Real load, Real displacement, Real mass) {
  if (!(load > 0) || !(displacement > 0) || !(mass > 0)) return 0;
  // delta / T with T = 2 pi sqrt(M delta / P), the period of the sample's mass on the secant
  // stiffness P / delta (as the stop rule's hold, dem/simulate.cpp).
  return rate_per_period / (2 * std::numbers::pi) * std::sqrt(load * displacement / mass);
}

Real approach_taper(Real utilization, Real from, Real to) {
  if (utilization >= to) return 0;
  if (utilization <= from) return 1;
  return (to - utilization) / (to - from);
}

Real LoadingPacer::approach_factor(Real load, Real displacement) const {
  const Real top = set_.approach_speed / set_.loading_speed;
  Real f = top;
  if (set_.protocol == LoadingProtocol::Paced) {
    // The seating: at the loading speed until the load has built up enough to time it.
    const Real v = paced_speed(set_.rate_per_period, load, displacement, set_.sample_mass);
    f = std::clamp(v / set_.loading_speed, Real(1), top);
  }
  // No taper: the approach's own factor, to the bit (1 + (f - 1) need not round to f).
  if (set_.taper_to >= 1) return f;
  return 1 + (f - 1) * taper_;
}

Real LoadingPacer::factor(const Simulation& run, Real load, Real displacement) {
  const State& s = run.state_without_bond_history();
  // The elastic approach: no servo before the load has built up (R of a first contact, P near
  // 0, means nothing).
  if (s.softening_bonds == 0) {
    // No taper (u_b = 1) needs no pass over the bonds: the approach ends at u = 1 anyway.
    if (set_.taper_to < 1 && s.step % kEvery == 0)
      taper_ = approach_taper(run.bond_utilization(), set_.taper_from, set_.taper_to);
    return approach_factor(load, displacement);
  }
  if (set_.protocol == LoadingProtocol::TwoSpeed) return 1;
  if (s.step % kEvery == 0)
    factor_ = balanced_speed_factor(unbalanced_force_ratio(s.f, load), set_.unbalanced_ratio);
  return factor_;
}

}  // namespace dem
