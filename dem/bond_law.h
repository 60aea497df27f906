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
[[gnu::always_inline]] inline BondEvent parallel_bond(const BondParams& p, BondState& s, const PairStep& k, PairLoad& out) {
  const Vec3& n = k.normal;
  // Incremental shear force and moments, rotated with the contact frame (SPEC 2).
  // Worked on in registers and stored once: updating the history in place made every step
  // reload a Vec3 that had just been stored in two pieces (a store-forwarding stall that was
  // the hottest instruction of the bond loop, perf). Same arithmetic, bit-identical.
  const FrameRotation frame = frame_rotation(n, k.tilt, k.spin);
  Vec3 shear_el = s.shear, bend = s.bend;
  carry_with_frame(shear_el, n, frame);
  carry_with_frame(bend, n, frame);
  shear_el -= p.ks * k.slip;
  const Real twist_increment = n.dot(k.rotation);
  bend -= p.kb * (k.rotation - n * twist_increment);
  s.twist -= p.kt * twist_increment;
  s.shear = shear_el;
  s.bend = bend;
  const Real extension = k.distance - p.length0;  // > 0 in tension

  // Damage is driven by the beam-theory edge stress of the undamaged bond (Eq. 1), as an
  // equivalent extension u_eq = sigma_max A / Kn; it never heals (history maximum).
  const Real u_eq = extension + p.bend_to_extension * bend.norm();
  if (u_eq > s.u_hist) {
    s.u_hist = u_eq;
    s.secant = secant_factor(p, u_eq);
    if (u_eq >= p.u_max) return BondEvent::BrokeTension;
  }
  // Tension follows the damaged secant (1 - omega) Kn (Eq. 5); a crack closes in compression.
  const Real fn = extension > 0 ? s.secant * p.kn * extension : p.kn * extension;  // tension > 0
  const Vec3 shear = s.secant * shear_el;
  const Real twist = s.secant * s.twist;

  // Mohr-Coulomb shear strength with bond friction, reduced by damage (Eqs. 3, 8).
  // tau_max = |Fs| / A + |Mt| Rb / J > tau_b (Eq. 1), compared as |Fs| > A (tau_b - |Mt| Rb / J)
  // in squares: no sqrt on the hot path.
  const Real sigma_c = fn < 0 ? -fn / p.area : 0;
  const Real tau_b = shear_reduction(p, s) * p.shear_strength + p.mu_b * sigma_c;
  const Real shear_room = p.area * (tau_b - std::abs(twist) * p.edge_twist);
  if (shear_room < 0 || shear.squaredNorm() > shear_room * shear_room)
    return BondEvent::BrokeShear;  // no shear softening: breaks at once

  out.force = -fn * n + shear;
  out.moment = s.secant * bend + twist * n;
  return BondEvent::None;
}

}  // namespace dem
