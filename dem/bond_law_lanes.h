// The parallel bond law of Ji et al. (2016), Eqs. 1-8 (dem/bond_law.h), on a number type T:
// Real for one bond, or lanes of several bonds (dem/lanes.h). Eigen-free, so that the bond kernel
// can be compiled for wider instruction sets without sharing any inline function with baseline
// code.
#pragma once

#include "dem/lanes.h"

namespace dem {

// 1 - omega for a history extension u (Eqs. 5-7, linear softening): 1 up to u0, then the secant
// of the softening line f = F_max (1 + Kns/Kn) - Kns u, reaching 0 at u_max.
// On Real or Lanes (dem/lanes.h), P a BondParams or its lanes: both branches are computed.
template <class T, class P>
inline T secant_factor(const P& p, T u) {
  const T soft = (p.f_max * (1 + p.kns / p.kn) - p.kns * u) / (p.kn * u);
  return u <= p.u0 ? splat<T>(1) : u >= p.u_max ? splat<T>(0) : soft;
}

// The shear reduction factor of Eq. 8, lambda = residual tensile strength / sigma_n^b: 1 up
// to u0, then the softening line's force (1 - omega) Kn u_hist over F_max. It scales the shear
// and twisting stiffness and the shear strength alike.
template <class T, class P>
[[gnu::always_inline]] inline T shear_reduction(const P& p, T u_hist, T secant) {
  return u_hist <= p.u0 ? splat<T>(1) : secant * p.kn * u_hist / p.f_max;
}

// The bond law on a number type T: Real for one bond, Lanes for two at once (dem/lanes.h; the
// bond loop in dem/simulation.cpp). Branch-free, so that both lanes take the same path: every
// alternative is computed and the right one selected, with the arithmetic of each unchanged.
template <class T>
struct PairStepT {  // PairStep on T
  V3<T> normal;
  T distance;
  V3<T> slip, rotation, tilt;
  T spin;
};
template <class T>
struct BondHistory {  // the history half of BondState on T
  V3<T> shear, bend;
  T twist, u_hist, secant;
};
template <class T>
struct BondStep {  // what one step gives: the load on j, and whether the bond broke
  V3<T> force, moment;
  decltype(T{} < T{}) tension, shear;  // broke in tension (wins) / in shear: load not applied
};

// frame_rotation() and carry_with_frame() on T.
template <class T>
struct FrameRotationT {
  V3<T> a;
  T c;
};
template <class T>
[[gnu::always_inline]] inline FrameRotationT<T> frame_rotation(const PairStepT<T>& k) {
  const V3<T> a = 0.5 * (k.tilt + (k.normal - 0.5 * cross(k.tilt, k.normal)) * k.spin);
  return {a, 2 / (1 + dot(a, a))};
}
template <class T>
[[gnu::always_inline]] inline V3<T> carry_with_frame(V3<T> v, const V3<T>& normal,
                                                     const FrameRotationT<T>& r) {
  const V3<T> av = cross(r.a, v);
  v = v + r.c * (av + cross(r.a, av));
  return v - normal * dot(normal, v);
}

// Advances the bond one step. P holds the BondParams fields (on T) that the law reads.
template <class T, class P>
[[gnu::always_inline]] inline BondStep<T> bond_law(const P& p, BondHistory<T>& s,
                                                   const PairStepT<T>& k) {
  const V3<T>& n = k.normal;
  const T zero = splat<T>(0);
  // Incremental shear force and moments, carried with the contact frame (docs/model.md 2).
  const FrameRotationT<T> frame = frame_rotation(k);
  const V3<T> shear_el = carry_with_frame(s.shear, n, frame) - p.ks * k.slip;
  const T twist_increment = dot(n, k.rotation);
  const V3<T> bend = carry_with_frame(s.bend, n, frame) - p.kb * (k.rotation - n * twist_increment);
  s.twist = s.twist - p.kt * twist_increment;
  s.shear = shear_el;
  s.bend = bend;
  const T extension = k.distance - p.length0;  // > 0 in tension

  // Damage is driven by the beam-theory edge stress of the undamaged bond (Eq. 1), as an
  // equivalent extension u_eq = sigma_max A / Kn; it never heals (history maximum).
  const T u_eq = extension + p.bend_to_extension * lane_sqrt(dot(bend, bend));
  const auto grows = u_eq > s.u_hist;
  s.secant = grows ? secant_factor(p, u_eq) : s.secant;
  s.u_hist = grows ? u_eq : s.u_hist;
  BondStep<T> out;
  out.tension = grows & (u_eq >= p.u_max);
  // Tension follows the damaged secant (1 - omega) Kn (Eq. 5); a crack closes in compression.
  // The bending moment is the normal stress's (k_b = (Kn / A) I): it follows the secant too.
  const T fn = extension > zero ? s.secant * p.kn * extension : p.kn * extension;  // tension > 0
  // Eq. 8: the shear stiffness and strength both fall by lambda = residual tensile strength /
  // sigma_n^b, so that without bond friction a damaged bond fails at the shear displacement of
  // an intact one. The twist is a shear stress (k_t = (Ks / A) J): lambda too.
  const T lambda = shear_reduction(p, s.u_hist, s.secant);
  const V3<T> shear = lambda * shear_el;
  const T twist = lambda * s.twist;

  // Mohr-Coulomb shear strength with bond friction, reduced by damage (Eqs. 3, 8).
  // tau_max = |Fs| / A + |Mt| Rb / J > tau_b (Eq. 1), compared as |Fs| > A (tau_b - |Mt| Rb / J)
  // in squares: no sqrt on the hot path. No shear softening: the bond breaks at once.
  const T sigma_c = fn < zero ? -fn / p.area : zero;
  const T tau_b = lambda * p.shear_strength + p.mu_b * sigma_c;
  const T shear_room = p.area * (tau_b - lane_abs(twist) * p.edge_twist);
  out.shear = (shear_room < zero) | (dot(shear, shear) > shear_room * shear_room);
  out.force = -fn * n + shear;
  out.moment = s.secant * bend + twist * n;
  return out;
}

}  // namespace dem
