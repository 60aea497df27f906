#include "dem/loading_protocol.h"

#include <cmath>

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

Real LoadingPacer::factor(const Simulation& run, Real load) {
  const State& s = run.state_without_bond_history();
  // The elastic approach is the same in both: no servo before the load has built up (R of a
  // first contact, P near 0, means nothing).
  if (s.softening_bonds == 0) return approach_factor_;
  if (protocol_ == LoadingProtocol::TwoSpeed) return 1;
  if (s.step % kEvery == 0)
    factor_ = balanced_speed_factor(unbalanced_force_ratio(s.f, load), bound_);
  return factor_;
}

}  // namespace dem
