// The bond kernel's body on lanes of type T (dem/bond_kernel.h), included once by each of the
// files that compile it for an instruction set. Everything it calls is inlined into it.
#pragma once

#include <cstring>

#include "dem/bond_kernel.h"
#include "dem/bond_law_lanes.h"
#include "dem/pair_kinematics.h"

namespace dem {

template <class T, bool Viscous>
[[gnu::always_inline]] inline void bond_kernel_body(const BondKernelArgs& a, Index begin,
                                                    Index end) {
  constexpr int W = lane_count<T>;
  using Mask = decltype(T{} < T{});
  Real* const col = a.columns;
  const Index stride = a.stride;
  for (Index k = begin; k < end; k += W) {
    const auto ld = [&](int c) { return load_lanes<T>(col + c * stride + k); };
    const auto st = [&](int c, const T& v) { store_lanes(col + c * stride + k, v); };
    // Gather the pair's kinematics, one lane per bond: x, v, w of i, then of j, by component.
    alignas(64) Real gathered[18][W];
    for (int l = 0; l < W; ++l) {
      const Index pi = 3 * a.i[k + l], pj = 3 * a.j[k + l];
      for (int c = 0; c < 3; ++c) {
        gathered[c][l] = a.x[pi + c], gathered[3 + c][l] = a.v[pi + c],
        gathered[6 + c][l] = a.w[pi + c];
        gathered[9 + c][l] = a.x[pj + c], gathered[12 + c][l] = a.v[pj + c],
                     gathered[15 + c][l] = a.w[pj + c];
      }
    }
    const auto gv = [&](int c) {
      return V3<T>{load_lanes<T>(gathered[c]), load_lanes<T>(gathered[c + 1]),
                   load_lanes<T>(gathered[c + 2])};
    };
    const V3<T> xi = gv(0), vi = gv(3), wi = gv(6), xj = gv(9), vj = gv(12), wj = gv(15);
    const struct {
      T length0, kn, ks, kb, kt, area, edge_twist, bend_to_extension, f_max, u0, u_max, kns,
          shear_strength, mu_b;
    } p{ld(kColLength0),
        ld(kColKn),
        ld(kColKs),
        ld(kColKb),
        ld(kColKt),
        ld(kColArea),
        ld(kColEdgeTwist),
        ld(kColBendToExtension),
        ld(kColFmax),
        ld(kColU0),
        ld(kColUmax),
        ld(kColKns),
        ld(kColShearStrength),
        ld(kColMuB)};
    const V3<T> normal_before{ld(kColNx), ld(kColNy), ld(kColNz)};
    const PairKinematics<T> g =
        pair_kinematics(xi, xj, vi, vj, wi, wj, ld(kColRi), ld(kColRj), normal_before, a.dt);
    BondHistory<T> h{{ld(kColShearX), ld(kColShearY), ld(kColShearZ)},
                     {ld(kColBendX), ld(kColBendY), ld(kColBendZ)},
                     ld(kColTwist),
                     ld(kColUHist),
                     ld(kColSecant)};
    const Mask was_softening = h.u_hist > p.u0;
    BondStep<T> r = bond_law(p, h, g.k);
    if constexpr (Viscous) {  // viscous damping: c = 2 zeta sqrt(m_eff k) on vn and vt
      const V3<T>& n = g.k.normal;
      const T vn = dot(n, g.v_rel);
      const V3<T> vt = g.v_rel - vn * n;
      r.force = r.force + -2 * a.zeta * (ld(kColViscN) * vn * n + ld(kColViscS) * vt);
    }
    // The load on j, the opposite on i, and the torques of the force: r x F for both.
    const V3<T> arm_torque = -cross(g.k.normal, r.force);
    const V3<T> t_j = g.a_j * arm_torque + r.moment, t_i = g.a_i * arm_torque - r.moment;
    const Mask starts_softening = ~was_softening & ((h.u_hist > p.u0) | r.tension | r.shear);
    st(kColNx, g.k.normal.x), st(kColNy, g.k.normal.y), st(kColNz, g.k.normal.z);
    st(kColShearX, h.shear.x), st(kColShearY, h.shear.y), st(kColShearZ, h.shear.z);
    st(kColBendX, h.bend.x), st(kColBendY, h.bend.y), st(kColBendZ, h.bend.z);
    st(kColTwist, h.twist), st(kColUHist, h.u_hist), st(kColSecant, h.secant);
    st(kColFx, r.force.x), st(kColFy, r.force.y), st(kColFz, r.force.z);
    st(kColTix, t_i.x), st(kColTiy, t_i.y), st(kColTiz, t_i.z);
    st(kColTjx, t_j.x), st(kColTjy, t_j.y), st(kColTjz, t_j.z);
    const Mask events = (r.tension & kEventTension) | (r.shear & kEventShear) |
                        (starts_softening & kEventStartsSoftening);
    std::memcpy(a.events + k, &events, sizeof events);
  }
}

}  // namespace dem
