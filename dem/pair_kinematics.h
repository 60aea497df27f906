// Relative kinematics of a sphere pair in one step, on a number type T (Real or lanes,
// dem/lanes.h), shared by the bond kernel (dem/bond_kernel_impl.h) and the contact loop.
#pragma once

#include "dem/bond_law_lanes.h"

namespace dem {

// Kinematics of a sphere pair this step, on T (dem/lanes.h): one pair or several at once. r_i =
// a_i n and r_j = -a_j n are the lever arms from the centres to the contact point, which sits
// in the middle of the overlap (or gap).
template <class T>
struct PairKinematics {
  PairStepT<T> k;
  T a_i, a_j;
  V3<T> v_rel;
};
template <class T>
[[gnu::always_inline]] inline PairKinematics<T> pair_kinematics(
    const V3<T>& xi, const V3<T>& xj, const V3<T>& vi, const V3<T>& vj, const V3<T>& wi,
    const V3<T>& wj, T ri, T rj, const V3<T>& normal_before, Real dt) {
  PairKinematics<T> g;
  const V3<T> d = xj - xi;
  g.k.distance = lane_sqrt(dot(d, d));
  g.k.normal = d / g.k.distance;
  const V3<T>& n = g.k.normal;
  g.a_i = 0.5 * (g.k.distance + ri - rj);
  g.a_j = 0.5 * (g.k.distance + rj - ri);
  // The half-step velocities move the pair from the last step's geometry to this one's, so
  // the lever arms are taken along the mid-step normal: a rigid rotation then gives no slip to
  // second order in dt.
  const V3<T> n_mid = 0.5 * (n + normal_before);
  g.v_rel = (vj - vi) - cross(g.a_i * wi + g.a_j * wj, n_mid);
  g.k.slip = (g.v_rel - n * dot(n, g.v_rel)) * dt;
  g.k.rotation = (wj - wi) * dt;
  g.k.tilt = cross(normal_before, n);
  g.k.spin = 0.5 * dot(n_mid, wi + wj) * dt;
  return g;
}

}  // namespace dem
