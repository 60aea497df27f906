// Linear frictional contact after breakage (SPEC 2.3) and against tools (SPEC 3): same Kn and Ks
// as the bonds, compression only, no cohesion, the shear spring capped at the Coulomb limit.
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

}  // namespace dem
