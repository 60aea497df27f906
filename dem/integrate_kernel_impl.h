// The integration kernel's body on lanes of type T (dem/integrate_kernel.h), included once by
// each of the files that compile it for an instruction set. Everything it calls is inlined into
// it. Each operation is the one the scalar Eigen loop did, in its order (a scalar times a
// vector: the scalars multiplied first), so every lane gives that loop's bits.
#pragma once

#include "dem/integrate_kernel.h"
#include "dem/lanes.h"

namespace dem {

// 1, -1 or 0 (also for a NaN), as (a > 0) - (a < 0).
template <class T>
[[gnu::always_inline]] inline T sign_of(T a) {
  const T zero = splat<T>(0), one = splat<T>(1);
  return a > zero ? one : a < zero ? -one : zero;
}

// Particles k, k + 1, ..., k + valid - 1 (valid <= the lanes; a spare lane repeats the last one,
// computed and dropped), their terms added to `sums` in particle order.
template <class T, bool Local>
[[gnu::always_inline]] inline void integrate_lanes(const IntegrateKernelArgs& a, Index k, int valid,
                                                   IntegrateSums& sums) {
  const auto q = [&](int l) { return k + (l < valid ? l : valid - 1); };
  const auto scalar = [&](const Real* p) { return pack_lanes<T>([&](int l) { return p[q(l)]; }); };
  const auto vector = [&](const Real* p) {
    return V3<T>{pack_lanes<T>([&](int l) { return p[3 * q(l)]; }),
                 pack_lanes<T>([&](int l) { return p[3 * q(l) + 1]; }),
                 pack_lanes<T>([&](int l) { return p[3 * q(l) + 2]; })};
  };
  const auto store = [&](Real* p, const V3<T>& v) {
    for (int l = 0; l < valid; ++l)
      p[3 * (k + l)] = v.x[l], p[3 * (k + l) + 1] = v.y[l], p[3 * (k + l) + 2] = v.z[l];
  };
  const Real dt = a.dt;
  V3<T> f = vector(a.f), t = vector(a.t);
  const V3<T> v_old = vector(a.v), w_old = vector(a.w);
  const T inv_mass = scalar(a.inv_mass), inv_inertia = scalar(a.inv_inertia);
  V3<T> fd{splat<T>(0), splat<T>(0), splat<T>(0)}, td = fd;
  if constexpr (Local) {
    // Cundall local non-viscous damping: each component of the out-of-balance force is
    // reduced by alpha |F| against the motion. The motion is the velocity at time t,
    // v(t - dt/2) + dt/2 a (as YADE does): the half-step-old sign lags the fast modes by up
    // to a quarter period near the critical step and then feeds them instead of damping.
    const V3<T> v_now = v_old + 0.5 * dt * inv_mass * f;
    const V3<T> w_now = w_old + 0.5 * dt * inv_inertia * t;
    const Real alpha = a.alpha;
    fd = {alpha * lane_abs(f.x) * sign_of(v_now.x), alpha * lane_abs(f.y) * sign_of(v_now.y),
          alpha * lane_abs(f.z) * sign_of(v_now.z)};
    td = {alpha * lane_abs(t.x) * sign_of(w_now.x), alpha * lane_abs(t.y) * sign_of(w_now.y),
          alpha * lane_abs(t.z) * sign_of(w_now.z)};
    f = f - fd;
    t = t - td;
  }
  const V3<T> v = v_old + dt * inv_mass * f;
  const V3<T> x = vector(a.x) + dt * v;
  const V3<T> w = w_old + dt * inv_inertia * t;  // spheres: isotropic inertia, no gyroscopic term
  store(a.v, v);
  store(a.x, x);
  store(a.w, w);
  // The work damping removed in this step, with the velocity the leapfrog actually moves at,
  // (v(t - dt/2) + v(t + dt/2)) / 2: it then balances the kinetic energy change exactly.
  // (v(t) from the undamped force overestimated it by alpha^2 |F|^2 dt^2 / 2m, enough in
  // fast modes to make a stable run look as if it created energy.)
  const T damped = 0.5 * dt * (dot(fd, v_old + v) + dot(td, w_old + w));
  const T v2 = dot(v, v), w2 = dot(w, w);
  const T radius = scalar(a.radius);
  const T kinetic = scalar(a.mass) * v2 + w2 / inv_inertia;
  const T speed2 = v2 + w2 * radius * radius;
  for (int l = 0; l < valid; ++l) {
    sums.damped += damped[l];
    sums.kinetic += kinetic[l];
    sums.speed2 = sums.speed2 < speed2[l] ? speed2[l] : sums.speed2;  // as std::max
  }
}

template <class T, bool Local>
[[gnu::always_inline]] inline IntegrateSums integrate_kernel_body(const IntegrateKernelArgs& a,
                                                                  Index begin, Index end) {
  constexpr int W = lane_count<T>;
  IntegrateSums sums;
  Index k = begin;
  for (; k + W <= end; k += W) integrate_lanes<T, Local>(a, k, W, sums);
  if (k < end) integrate_lanes<T, Local>(a, k, static_cast<int>(end - k), sums);
  return sums;
}

}  // namespace dem
