// Linear frictional contact after breakage (docs/model.md 2.3) and against tools (docs/model.md 3):
// same Kn and Ks as the bonds, compression only, no cohesion, the shear spring capped at the
// Coulomb limit.
#pragma once

#include "dem/bond_law.h"

namespace dem {

// overlap > 0 when the spheres (or sphere and tool) interpenetrate [m]. The load is on j (the
// particle, for a tool) with k.normal pointing from i (or the tool) towards j.
inline void frictional_contact(Real kn, Real ks, Real mu, Real overlap, const PairStep& k,
                               Vec3& shear, PairLoad& out) {
  if (overlap <= 0) {  // apart: no force, no memory
    shear.setZero();
    out = PairLoad{};
    return;
  }
  // In registers, stored once (see parallel_bond): same arithmetic.
  Vec3 fs = shear;
  carry_with_frame(fs, k.normal, k.tilt, k.spin);
  fs -= ks * k.slip;
  const Real fn = kn * overlap;
  const Real limit = mu * fn;
  const Real s2 = fs.squaredNorm();
  if (s2 > limit * limit) fs *= limit / std::sqrt(s2);  // sliding: Coulomb
  shear = fs;
  out.force = fn * k.normal + fs;
  out.moment.setZero();
}

// frictional_contact() on T (dem/lanes.h), branch-free: returns the force on j and updates the
// shear spring; the moment is zero.
template <class T, class K>
[[gnu::always_inline]] inline V3<T> frictional_contact(const K& kn, const K& ks, Real mu, T overlap,
                                                       const PairStepT<T>& k, V3<T>& shear) {
  const T zero = splat<T>(0);
  V3<T> fs = carry_with_frame(shear, k.normal, frame_rotation(k)) - ks * k.slip;
  const T fn = kn * overlap;
  const T limit = mu * fn;
  const T s2 = dot(fs, fs);
  const auto sliding = s2 > limit * limit;  // Coulomb
  const V3<T> capped = fs * (limit / lane_sqrt(s2));
  fs = {sliding ? capped.x : fs.x, sliding ? capped.y : fs.y, sliding ? capped.z : fs.z};
  const V3<T> force = fn * k.normal + fs;
  const auto apart = overlap <= zero;  // no force, no memory
  shear = {apart ? zero : fs.x, apart ? zero : fs.y, apart ? zero : fs.z};
  return {apart ? zero : force.x, apart ? zero : force.y, apart ? zero : force.z};
}

}  // namespace dem
