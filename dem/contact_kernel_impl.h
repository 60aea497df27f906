// The contact kernel's body on lanes of type T (dem/contact_kernel.h), included once by each of
// the files that compile it for an instruction set. Everything it calls is inlined into it.
#pragma once

#include "dem/contact_kernel.h"
#include "dem/contact_law.h"
#include "dem/pair_kinematics.h"

namespace dem {

template <class T, bool Viscous>
[[gnu::always_inline]] inline void contact_kernel_body(const ContactKernelArgs& a, Index begin,
                                                       Index end) {
  constexpr int W = lane_count<T>;
  using Mask = decltype(T{} < T{});
  for (Index k = begin; k < end; k += W) {
    // One contact per lane: the lanes are built from scalar loads (inserted into the register,
    // no staging in memory).
    const Real *xi[W], *xj[W], *vi[W], *vj[W], *wi[W], *wj[W], *normal[W], *shear_in[W];
    Real ri[W], rj[W], reach[W], kn_l[W], ks_l[W], inv_mi[W], inv_mj[W];
    for (int l = 0; l < W; ++l) {
      const Index q = k + l < end ? k + l : end - 1;
      const Index i = *a.i[q], j = *a.j[q];
      xi[l] = a.x + 3 * i, vi[l] = a.v + 3 * i, wi[l] = a.w + 3 * i;
      xj[l] = a.x + 3 * j, vj[l] = a.v + 3 * j, wj[l] = a.w + 3 * j;
      normal[l] = a.normal[q], shear_in[l] = a.shear[q];
      ri[l] = a.radius[i], rj[l] = a.radius[j];
      // The contact distance: the generation distance of a broken bond, else the radius sum.
      reach[l] = *a.from_bond[q] ? *a.rest[q] : ri[l] + rj[l];
      kn_l[l] = *a.kn[q], ks_l[l] = *a.ks[q];
      inv_mi[l] = a.inv_mass[i], inv_mj[l] = a.inv_mass[j];
    }
    const auto ld = [&](const Real* v) { return pack_lanes<T>([&](int l) { return v[l]; }); };
    const auto gv = [&](const Real* const* p) {
      return V3<T>{pack_lanes<T>([&](int l) { return p[l][0]; }),
                   pack_lanes<T>([&](int l) { return p[l][1]; }),
                   pack_lanes<T>([&](int l) { return p[l][2]; })};
    };
    const PairKinematics<T> g = pair_kinematics(gv(xi), gv(xj), gv(vi), gv(vj), gv(wi), gv(wj),
                                                ld(ri), ld(rj), gv(normal), a.dt);
    const T overlap = ld(reach) - g.k.distance;
    const T kn = ld(kn_l), ks = ld(ks_l);
    V3<T> shear = gv(shear_in);
    V3<T> force = frictional_contact(kn, ks, a.mu, overlap, g.k, shear);
    if constexpr (Viscous) {  // viscous damping as for the bonds, where the pair touches
      const T m_eff = 1 / (ld(inv_mi) + ld(inv_mj));
      const V3<T>& n = g.k.normal;
      const T vn = dot(n, g.v_rel);
      const V3<T> vt = g.v_rel - vn * n;
      const V3<T> f =
          force + -2 * a.zeta * (lane_sqrt(m_eff * kn) * vn * n + lane_sqrt(m_eff * ks) * vt);
      const Mask touching = overlap > splat<T>(0);
      force = {touching ? f.x : force.x, touching ? f.y : force.y, touching ? f.z : force.z};
    }
    // A contact has no moment: the torques are those of the force at the contact point.
    const V3<T> arm_torque = -cross(g.k.normal, force);
    const V3<T> t_j = g.a_j * arm_torque, t_i = g.a_i * arm_torque;
    alignas(64) Real out[15][W];
    const V3<T> outputs[5] = {g.k.normal, shear, force, t_i, t_j};
    for (int o = 0; o < 5; ++o) {
      store_lanes(out[3 * o], outputs[o].x);
      store_lanes(out[3 * o + 1], outputs[o].y);
      store_lanes(out[3 * o + 2], outputs[o].z);
    }
    for (int l = 0; l < W && k + l < end; ++l) {
      Real *normal_out = a.normal[k + l], *shear_out = a.shear[k + l], *load = a.load + 9 * (k + l);
      for (int c = 0; c < 3; ++c) normal_out[c] = out[c][l], shear_out[c] = out[3 + c][l];
      for (int c = 0; c < 9; ++c) load[c] = out[6 + c][l];
    }
  }
}

}  // namespace dem
