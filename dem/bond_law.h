// The parallel bond law of Ji et al. (2016), after Potyondy & Cundall (2004): a pure function of
// the relative kinematics of one step, the bond's parameters and its history. Equation numbers
// are the paper's. Forces and moments are those acting on particle j; i gets the opposite force
// and moment (plus the torque of the force about its own centre, applied by the caller).
#pragma once

#include <cmath>

#include "dem/model.h"
#include "dem/result.h"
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

// Carries an in-plane history vector with the rotating pair (frame rotation of the incremental
// law), keeping its magnitude: a rigid rotation must change no force.
inline void carry_with_frame(Vec3& v, const Vec3& normal, const Vec3& tilt, Real spin) {
  const Real before = v.squaredNorm();
  if (before == 0) return;
  v -= v.cross(tilt);
  v -= v.cross(normal * spin);
  v -= normal * normal.dot(v);
  const Real after = v.squaredNorm();
  if (after > 0) v *= std::sqrt(before / after);
}

// 1 - omega for a history extension u (Eqs. 5-7, linear softening): 1 up to u0, then the secant
// of the softening line f = F_max (1 + Kns/Kn) - Kns u, reaching 0 at u_max.
inline Real secant_factor(const BondParams& p, Real u) {
  if (u <= p.u0) return 1;
  if (u >= p.u_max) return 0;
  return (p.f_max * (1 + p.kns / p.kn) - p.kns * u) / (p.kn * u);
}

// Shear reduction factor lambda = residual tensile strength / sigma_n^b (Eq. 8).
inline Real shear_reduction(const BondParams& p, const BondState& s) {
  if (s.u_hist <= p.u0) return 1;
  return s.secant * p.kn * s.u_hist / p.f_max;
}

// Advances the bond one step and returns its load on j, or reports the break (the load is then
// zero and the caller turns the pair into a contact).
inline BondEvent parallel_bond(const BondParams& p, BondState& s, const PairStep& k, PairLoad& out) {
  const Vec3& n = k.normal;
  // Incremental shear force and moments, rotated with the contact frame (SPEC 2).
  carry_with_frame(s.shear, n, k.tilt, k.spin);
  carry_with_frame(s.bend, n, k.tilt, k.spin);
  s.shear -= p.ks * k.slip;
  const Real twist_increment = n.dot(k.rotation);
  s.bend -= p.kb * (k.rotation - n * twist_increment);
  s.twist -= p.kt * twist_increment;
  const Real extension = k.distance - p.length0;  // > 0 in tension

  // Damage is driven by the beam-theory edge stress of the undamaged bond (Eq. 1), as an
  // equivalent extension u_eq = sigma_max A / Kn; it never heals (history maximum).
  const Real u_eq = extension + p.bend_to_extension * s.bend.norm();
  if (u_eq > s.u_hist) {
    s.u_hist = u_eq;
    s.secant = secant_factor(p, u_eq);
    if (u_eq >= p.u_max) return BondEvent::BrokeTension;
  }
  // Tension follows the damaged secant (1 - omega) Kn (Eq. 5); a crack closes in compression.
  const Real fn = extension > 0 ? s.secant * p.kn * extension : p.kn * extension;  // tension > 0
  const Vec3 shear = s.secant * s.shear;
  const Real twist = s.secant * s.twist;

  // Mohr-Coulomb shear strength with bond friction, reduced by damage (Eqs. 3, 8).
  const Real tau_max = shear.norm() / p.area + std::abs(twist) * p.edge_twist;  // Eq. 1
  const Real sigma_c = fn < 0 ? -fn / p.area : 0;
  const Real tau_b = shear_reduction(p, s) * p.shear_strength + p.mu_b * sigma_c;
  if (tau_max > tau_b) return BondEvent::BrokeShear;  // no shear softening: breaks at once

  out.force = -fn * n + shear;
  out.moment = s.secant * s.bend + twist * n;
  return BondEvent::None;
}

}  // namespace dem
