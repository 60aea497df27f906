// Linear frictional contact after breakage (docs/model.md 2.3) and against tools (docs/model.md 3):
// same Kn and Ks as the bonds, compression only, no cohesion, the shear spring capped at the
// Coulomb limit.
#pragma once

#include "dem/bond_law_lanes.h"

namespace dem {

// overlap > 0 when the spheres (or sphere and tool) interpenetrate [m]. The load is on j (the
// particle, for a tool) with k.normal pointing from i (or the tool) towards j.
// On T (Real or lanes, dem/lanes.h), branch-free: returns the force on j and updates the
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
