// The scaffolding of the stepping tests (tests/test_simulation*.cpp): a bonded pair, imposed
// kinematics through the leapfrog's own variables (setting x = x_prev + u with v = u / dt and
// w = theta / dt imposes a displacement u and a rotation theta exactly), and the energy of a
// bonded state.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <thread>
#include <vector>

#include "dem/critical_step.h"
#include "dem/model.h"
#include "dem/packing.h"
#include "dem/random.h"
#include "dem/simulate.h"
#include "dem/simulation.h"

namespace simtest {

using namespace dem;

constexpr Real kD = 0.020, kR = kD / 2;

Real rel_err(Real actual, Real expected) {
  return std::abs(actual - expected) / std::abs(expected);
}

StepSettings undamped(Real dt) {
  StepSettings s;
  s.dt = dt;
  s.damping = Damping::None;
  return s;
}

// Two touching spheres, i at the origin, j at D along `dir`.
Simulation pair_simulation(const Vec3& dir, Real dt, const Material& mat = Material{}) {
  const std::vector<Vec3> x{Vec3::Zero(), kD * dir.normalized()};
  Model m = build_model(x, {kR, kR}, mat, 1e-6);
  EXPECT_EQ(m.bonds.size(), 1u);
  return Simulation(std::move(m), x, undamped(dt));
}

// Imposes displacements u and rotations theta (per particle) over the next step.
void impose(Simulation& sim, const std::vector<Vec3>& u, const std::vector<Vec3>& theta) {
  State& s = sim.state();
  const Real dt = sim.settings().dt;
  for (size_t p = 0; p < s.x.size(); ++p) {
    s.v[p] = u[p] / dt;
    s.w[p] = theta[p] / dt;
    s.x[p] += u[p];
  }
}

// Places the particles at x (rotations unchanged) with zero velocities: the next step sees a
// pure change of distance, no slip.
void place(Simulation& sim, const std::vector<Vec3>& x) {
  State& s = sim.state();
  s.x = x;
  for (auto& v : s.v) v.setZero();
  for (auto& w : s.w) w.setZero();
}

// Energy of the bonds at positions x with the bond history in s (intact, undamaged bonds).
Real bond_energy(const Model& m, const State& s, const std::vector<Vec3>& x) {
  Real e = 0;
  for (size_t b = 0; b < m.bonds.size(); ++b) {
    const BondParams& p = m.bonds[b];
    const BondState& bs = s.bonds[b];
    if (bs.broken) continue;
    const Real ext = (x[p.j] - x[p.i]).norm() - p.length0;
    e += 0.5 * p.kn * ext * ext;
    e += 0.5 * (bs.shear.squaredNorm() / p.ks + bs.bend.squaredNorm() / p.kb +
                bs.twist * bs.twist / p.kt);
  }
  return e;
}

// One leapfrog step with an energy account. Before the step: x(t), v(t - dt/2); after it, the
// bond history holds the springs at t and v is v(t + dt/2). Reported at time t:
//   synchronised: 1/2 m v(t)^2 + U(t), v(t) = (v(t - dt/2) + v(t + dt/2)) / 2;
//   modified:     1/2 m v(t - dt/2) . v(t + dt/2) + U(t), which is exactly conserved by the
//                 leapfrog for a linear system (= 1/2 v(t)^2 + 1/2 w^2 x^2 (1 - w^2 dt^2 / 4)
//                 per mode), so any drift in it is a defect of the force law, not of sampling.
struct EnergySample {
  Real synchronised, modified, kinetic_half;
};

EnergySample step_with_energy(Simulation& sim) {
  const State& s = sim.state();
  const std::vector<Vec3> x0 = s.x, v0 = s.v, w0 = s.w;
  sim.step();
  const Particles& pp = sim.model().particles;
  Real ke_sync = 0, ke_mod = 0, ke_half = 0;
  for (Index i = 0; i < pp.size(); ++i) {
    const Real m = pp.mass[i], in = 1 / pp.inv_inertia[i];
    ke_sync += 0.5 * (m * (0.25 * (v0[i] + s.v[i]).squaredNorm()) +
                      in * 0.25 * (w0[i] + s.w[i]).squaredNorm());
    ke_mod += 0.5 * (m * v0[i].dot(s.v[i]) + in * w0[i].dot(s.w[i]));
    ke_half += 0.5 * (m * s.v[i].squaredNorm() + in * s.w[i].squaredNorm());
  }
  const Real u = bond_energy(sim.model(), sim.state(), x0);  // state(): the history after the step
  return {ke_sync + u, ke_mod + u, ke_half};
}

}  // namespace simtest
