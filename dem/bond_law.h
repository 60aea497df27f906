// The parallel bond law of Ji et al. (2016), after Potyondy & Cundall (2004), is written once on
// a number type in dem/bond_law_lanes.h (Real for one bond, lanes for several); equation
// numbers are the paper's. Forces and moments are those acting on particle j; i gets the
// opposite force and moment (plus the torque of the force about its own centre, applied by the
// caller). This header bridges Eigen vectors to it.
#pragma once

#include "dem/bond_law_lanes.h"
#include "dem/types.h"

namespace dem {

// Between Eigen vectors and V3 lanes (dem/lanes.h).
inline V3<Real> v3(const Vec3& v) {
  return {v.x(), v.y(), v.z()};
}
inline Vec3 vec3(const V3<Real>& v) {
  return {v.x, v.y, v.z};
}
inline V3<Lanes> v3(const Vec3& a, const Vec3& b) {  // a in lane 0, b in lane 1
  return {Lanes{a.x(), b.x()}, Lanes{a.y(), b.y()}, Lanes{a.z(), b.z()}};
}
inline Vec3 lane(const V3<Lanes>& v, int l) {
  return {v.x[l], v.y[l], v.z[l]};
}

}  // namespace dem
