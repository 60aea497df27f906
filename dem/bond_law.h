// The parallel bond law of Ji et al. (2016), after Potyondy & Cundall (2004): a pure function of
// the relative kinematics of one step, the bond's parameters and its history. Equation numbers
// are the paper's. Forces and moments are those acting on particle j; i gets the opposite force
// and moment (plus the torque of the force about its own centre, applied by the caller).
#pragma once

#include <cmath>

#include "dem/bond_law_lanes.h"
#include "dem/model.h"
#include "dem/result.h"
#include "dem/state.h"

namespace dem {

// Between Eigen vectors and V3 lanes (dem/lanes.h).
inline V3<Real> v3(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
inline Vec3 vec3(const V3<Real>& v) { return {v.x, v.y, v.z}; }
inline V3<Lanes> v3(const Vec3& a, const Vec3& b) {  // a in lane 0, b in lane 1
  return {Lanes{a.x(), b.x()}, Lanes{a.y(), b.y()}, Lanes{a.z(), b.z()}};
}
inline Vec3 lane(const V3<Lanes>& v, int l) { return {v.x[l], v.y[l], v.z[l]}; }


// Relative kinematics of one step at the contact point.
struct PairStep {
  Vec3 normal;    // unit normal i -> j now
  Real distance;  // centre distance now [m]
  Vec3 slip;      // tangential relative displacement of j at the contact point this step [m]
  Vec3 rotation;  // relative rotation increment (w_j - w_i) dt [rad]
  Vec3 tilt;      // rotation of the normal this step, n_old x n_new [rad]
  Real spin;      // mean spin of the pair about the normal times dt [rad]
};

struct PairLoad {
  Vec3 force = Vec3::Zero();   // on j [N]
  Vec3 moment = Vec3::Zero();  // on j, besides the torque of the force [N m]
};

enum class BondEvent { None, BrokeTension, BrokeShear };

// The rotation of the contact frame in one step: the normal's tilt plus the pair's mean spin
// about the normal, as a Cayley (Rodrigues-Gibbs) rotation: a = phi / 2 rotates a vector by
// v + c (a x v + a x (a x v)), c = 2 / (1 + a.a), which is exactly orthogonal, so a rigid rotation
// changes no force magnitude, with no sqrt.
struct FrameRotation {
  Vec3 a;
  Real c;
};
inline FrameRotation frame_rotation(const Vec3& normal, const Vec3& tilt, Real spin) {
  // The spin axis: the mid-step normal, n - tilt x n / 2 to second order.
  const Vec3 a = 0.5 * (tilt + (normal - 0.5 * tilt.cross(normal)) * spin);
  return {a, 2 / (1 + a.squaredNorm())};
}

// Carries an in-plane history vector with the rotating pair (the frame rotation of the
// incremental law), then removes the sliver of normal component left by the tilt's O(theta^3)
// mismatch.
inline void carry_with_frame(Vec3& v, const Vec3& normal, const FrameRotation& r) {
  const Vec3 av = r.a.cross(v);
  v += r.c * (av + r.a.cross(av));
  v -= normal * normal.dot(v);
}
inline void carry_with_frame(Vec3& v, const Vec3& normal, const Vec3& tilt, Real spin) {
  carry_with_frame(v, normal, frame_rotation(normal, tilt, spin));
}

// Shear reduction factor lambda = residual tensile strength / sigma_n^b (Eq. 8).
inline Real shear_reduction(const BondParams& p, const BondState& s) {
  return shear_reduction(p, s.u_hist, s.secant);
}

// One bond, on BondState: returns its load on j, or reports the break (the load is then zero
// and the caller turns the pair into a contact).
inline BondEvent parallel_bond(const BondParams& p, BondState& s, const PairStep& k, PairLoad& out) {
  BondHistory<Real> h{v3(s.shear), v3(s.bend), s.twist, s.u_hist, s.secant};
  const BondStep<Real> r = bond_law(p, h, PairStepT<Real>{v3(k.normal), k.distance, v3(k.slip),
                                                          v3(k.rotation), v3(k.tilt), k.spin});
  s.shear = vec3(h.shear);
  s.bend = vec3(h.bend);
  s.twist = h.twist;
  s.u_hist = h.u_hist;
  s.secant = h.secant;
  if (r.tension) return BondEvent::BrokeTension;
  if (r.shear) return BondEvent::BrokeShear;
  out.force = vec3(r.force);
  out.moment = vec3(r.moment);
  return BondEvent::None;
}

}  // namespace dem
