// The interaction laws (dem/bond_law_lanes.h, dem/contact_law.h) at width 1, on Eigen types, for
// the closed-form and property tests: one hand-made step of a pair in, its load and event out.
// Thin wrappers: the arithmetic is the kernel's.
#pragma once

#include "dem/bond_law.h"
#include "dem/contact_law.h"
#include "dem/model.h"
#include "dem/state.h"

namespace dem {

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

inline PairStepT<Real> lane_step(const PairStep& k) {
  return {v3(k.normal), k.distance, v3(k.slip), v3(k.rotation), v3(k.tilt), k.spin};
}

// lambda of Eq. 8 for a bond's history.
inline Real shear_reduction(const BondParams& p, const BondState& s) {
  return shear_reduction(p, s.u_hist, s.secant);
}

// One bond, on BondState: returns its load on j, or reports the break (the load is then zero).
inline BondEvent parallel_bond(const BondParams& p, BondState& s, const PairStep& k,
                               PairLoad& out) {
  BondHistory<Real> h{v3(s.shear), v3(s.bend), s.twist, s.u_hist, s.secant};
  const BondStep<Real> r = bond_law(p, h, lane_step(k));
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

// The frictional contact: updates the shear spring, gives the load on j (no moment).
inline void frictional_contact(Real kn, Real ks, Real mu, Real overlap, const PairStep& k,
                               Vec3& shear, PairLoad& out) {
  V3<Real> h = v3(shear);
  out.force = vec3(frictional_contact(kn, ks, mu, overlap, lane_step(k), h));
  out.moment.setZero();
  shear = vec3(h);
}

// An in-plane history vector carried with the contact frame (the tilt and spin of a step).
inline void carry_with_frame(Vec3& v, const Vec3& normal, const Vec3& tilt, Real spin) {
  const PairStepT<Real> k{v3(normal), 0, {0, 0, 0}, {0, 0, 0}, v3(tilt), spin};
  v = vec3(carry_with_frame(v3(v), k.normal, frame_rotation(k)));
}

}  // namespace dem
