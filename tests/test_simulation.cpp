// The stepping machinery (dem/simulation.h) against closed forms and invariants: the loads of a
// bonded pair, the undamped pair's period, rigid-rotation invariance, balance of forces and
// moments over a lattice, energy conservation of the undamped leapfrog and a cantilever under a
// tip load (breakage, contacts and tools: tests/test_simulation_contacts.cpp).
//
// Kinematics are prescribed through the leapfrog's own variables: Simulation::step() evaluates
// loads at x(t) with the half-step velocities v(t - dt/2), w(t - dt/2), whose product with dt is
// the increment of the incremental shear and moment springs. Setting x = x_prev + u together with
// v = u / dt and w = theta / dt therefore imposes a displacement u and rotation theta exactly.

#include <gtest/gtest.h>

#include "tests/simulation_helpers.h"

namespace {

using namespace dem;
using namespace simtest;

// ---------------------------------------------------------------------------------------------
// Two bonded particles

struct PairLoads {
  Vec3 fi, fj, ti, tj;
};
PairLoads loads(const Simulation& sim) {
  const State& s = sim.state();
  return {s.f[0], s.f[1], s.t[0], s.t[1]};
}

// Momentum balance of a pair: f_i = -f_j, and no net moment about the origin.
void expect_balanced(const PairLoads& l, const std::vector<Vec3>& x, Real f_scale, Real t_scale) {
  EXPECT_LE((l.fi + l.fj).norm(), 1e-12 * f_scale);
  EXPECT_LE((l.ti + l.tj + x[0].cross(l.fi) + x[1].cross(l.fj)).norm(),
            1e-12 * (t_scale + kD * f_scale));
}

TEST(Simulation, PairNormalForceIsKnTimesExtension) {
  const Vec3 n = Vec3(1, -2, 2).normalized();
  Simulation sim = pair_simulation(n, 1e-7);
  const BondParams p = sim.model().bonds[0];
  const Real e = 3e-6;
  impose(sim, {Vec3::Zero(), e * n}, {Vec3::Zero(), Vec3::Zero()});
  const std::vector<Vec3> x = sim.state().x;
  sim.step();
  const PairLoads l = loads(sim);
  EXPECT_LT((l.fj + p.kn * e * n).norm(), 1e-9 * p.kn * e);  // pulls j back towards i
  EXPECT_LT((l.fi - p.kn * e * n).norm(), 1e-9 * p.kn * e);
  EXPECT_LT(l.ti.norm() + l.tj.norm(), 1e-12 * p.kn * e * kD);  // central force: no torque
  expect_balanced(l, x, p.kn * e, 0);
}

TEST(Simulation, PairShearForceIsKsTimesSlipWithLeverArmTorques) {
  const Vec3 n = Vec3::UnitX();
  Simulation sim = pair_simulation(n, 1e-7);
  const BondParams p = sim.model().bonds[0];
  const Real delta = 2e-7;
  impose(sim, {Vec3::Zero(), delta * Vec3::UnitY()}, {Vec3::Zero(), Vec3::Zero()});
  const std::vector<Vec3> x = sim.state().x;
  sim.step();
  const PairLoads l = loads(sim);
  const Vec3 d = x[1] - x[0];
  const Vec3 n_now = d.normalized();
  // Tangential slip of the contact point: the imposed displacement without its component along
  // the new normal. The small normal part of the motion is an extension of |d| - D.
  const Vec3 slip = delta * (Vec3::UnitY() - n_now * n_now.y());
  const Vec3 f_t = l.fj - n_now * n_now.dot(l.fj);
  EXPECT_LT((f_t + p.ks * slip).norm(), 1e-9 * p.ks * delta);
  EXPECT_NEAR(-n_now.dot(l.fj), p.kn * (d.norm() - kD), 1e-9 * p.ks * delta);
  // Torques: the force acts at the contact point, the middle of the centre line.
  const Vec3 c = 0.5 * (x[0] + x[1]);
  EXPECT_LT((l.tj - (c - x[1]).cross(l.fj)).norm(), 1e-9 * p.ks * delta * kR);
  EXPECT_LT((l.ti - (c - x[0]).cross(l.fi)).norm(), 1e-9 * p.ks * delta * kR);
  EXPECT_LT(rel_err(l.tj.z(), p.ks * delta * kR), 1e-6);  // j is turned against the slip
  expect_balanced(l, x, p.ks * delta, 0);
}

TEST(Simulation, PairBendingMomentIsKbTimesRelativeRotation) {
  const Vec3 n = Vec3::UnitX();
  Simulation sim = pair_simulation(n, 1e-7);
  const BondParams p = sim.model().bonds[0];
  const Vec3 theta(0, 0, 4e-5);  // j turns about z, perpendicular to the bond
  impose(sim, {Vec3::Zero(), Vec3::Zero()}, {Vec3::Zero(), theta});
  const std::vector<Vec3> x = sim.state().x;
  sim.step();
  const PairLoads l = loads(sim);
  // The contact point of j moves by theta x (-R n): a slip a_j n x theta, resisted by Ks.
  const Vec3 f_expected = -p.ks * kR * n.cross(theta);
  EXPECT_LT((l.fj - f_expected).norm(), 1e-9 * f_expected.norm());
  // Total torques in closed form: tj = -(kb + Ks R^2) theta, ti = (kb - Ks R^2) theta; the bond
  // moment itself is -kb theta on j.
  const Real ksr2 = p.ks * kR * kR;
  EXPECT_LT((l.tj + (p.kb + ksr2) * theta).norm(), 1e-9 * p.kb * theta.norm());
  EXPECT_LT((l.ti - (p.kb - ksr2) * theta).norm(), 1e-9 * p.kb * theta.norm());
  const Vec3 c = 0.5 * (x[0] + x[1]);
  EXPECT_LT((l.tj - (c - x[1]).cross(l.fj) + p.kb * theta).norm(), 1e-9 * p.kb * theta.norm());
  expect_balanced(l, x, f_expected.norm(), p.kb * theta.norm());
}

TEST(Simulation, PairTwistMomentIsKtTimesRelativeTwist) {
  const Vec3 n = Vec3(0, 1, 1).normalized();
  Simulation sim = pair_simulation(n, 1e-7);
  const BondParams p = sim.model().bonds[0];
  const Real phi = 5e-5;
  impose(sim, {Vec3::Zero(), Vec3::Zero()}, {-0.5 * phi * n, 0.5 * phi * n});
  const std::vector<Vec3> x = sim.state().x;
  sim.step();
  const PairLoads l = loads(sim);
  EXPECT_LE(l.fi.norm() + l.fj.norm(), 1e-12 * p.kt * phi / kR);  // a twist slips nothing
  EXPECT_LT((l.tj + p.kt * phi * n).norm(), 1e-9 * p.kt * phi);
  EXPECT_LT((l.ti - p.kt * phi * n).norm(), 1e-9 * p.kt * phi);
  expect_balanced(l, x, 0, p.kt * phi);
}

// ---------------------------------------------------------------------------------------------
// Undamped oscillation of a bonded pair

// Times of sign changes of y(t), linearly interpolated.
std::vector<Real> zero_crossings(const std::vector<Real>& t, const std::vector<Real>& y) {
  std::vector<Real> z;
  for (size_t k = 1; k < y.size(); ++k)
    if ((y[k - 1] < 0) != (y[k] < 0))
      z.push_back(t[k - 1] + (t[k] - t[k - 1]) * y[k - 1] / (y[k - 1] - y[k]));
  return z;
}

Real period_from_crossings(const std::vector<Real>& z) {
  EXPECT_GE(z.size(), 11u);
  if (z.size() < 3) return 0;
  return 2 * (z.back() - z.front()) / static_cast<Real>(z.size() - 1);
}

TEST(Simulation, UndampedPairAxialPeriod) {
  const Material mat;
  const Real kn = kPi * kD * mat.youngs_modulus / 4;
  const Real m = mat.density * 4.0 / 3.0 * kPi * kR * kR * kR;
  const Real period = 2 * kPi * std::sqrt(0.5 * m / kn);  // m_eff = m / 2
  Simulation sim = pair_simulation(Vec3::UnitX(), period / 2000);
  // Opposite velocities: amplitude 2 v0 / omega = 22 nm, far below u0 = 15 um.
  sim.state().v[0] = Vec3(-1e-3, 0, 0);
  sim.state().v[1] = Vec3(1e-3, 0, 0);
  std::vector<Real> t, ext;
  for (int k = 0; k < 10 * 2000; ++k) {
    sim.step();
    t.push_back(sim.state().time);
    ext.push_back((sim.state().x[1] - sim.state().x[0]).norm() - kD);
  }
  const Real measured = period_from_crossings(zero_crossings(t, ext));
  const Real err = std::abs(measured - period) / period;
  std::printf("[measure] axial pair period %.6e s vs 2 pi sqrt(m/(2 Kn)) = %.6e s: error %.2e\n",
              measured, period, err);
  EXPECT_LT(err, 0.005);
}

TEST(Simulation, UndampedPairTorsionPeriod) {
  const Material mat;
  Simulation probe = pair_simulation(Vec3::UnitX(), 1);
  const Real kt = probe.model().bonds[0].kt;
  const Real inertia = 1 / probe.model().particles.inv_inertia[0];
  const Real period = 2 * kPi * std::sqrt(0.5 * inertia / kt);
  Simulation sim = pair_simulation(Vec3::UnitX(), period / 2000);
  sim.state().w[0] = Vec3(-0.1, 0, 0);
  sim.state().w[1] = Vec3(0.1, 0, 0);
  std::vector<Real> t, twist;
  for (int k = 0; k < 10 * 2000; ++k) {
    t.push_back(sim.state().time);
    sim.step();
    twist.push_back(sim.state().t[1].x());  // the twisting moment at t
  }
  const Real measured = period_from_crossings(zero_crossings(t, twist));
  const Real err = std::abs(measured - period) / period;
  std::printf("[measure] torsional pair period error %.2e\n", err);
  EXPECT_LT(err, 0.005);
}

// ---------------------------------------------------------------------------------------------
// Rigid rotation of a loaded pair

// Loads the pair (stretch, shear, bend, twist), then turns both particles rigidly about an axis
// through the pair's centre by phi per step for `steps` steps, with constant spin phi / dt (what
// the leapfrog does with a freely spinning body). Returns the largest relative change of |f_j|,
// of its normal and tangential parts, of the bond moment on j and of the total torque on j.
enum class Axis { Perpendicular, Along, Oblique };
struct RotationDrift {
  Real force, normal, shear, moment, torque;
};
RotationDrift rigid_rotation_drift(Axis which, Real phi, int steps) {
  const Real dt = 1e-7;
  Simulation sim = pair_simulation(Vec3::UnitX(), dt);
  impose(sim, {Vec3::Zero(), Vec3(3e-6, 1e-6, -0.5e-6)},
         {Vec3(1e-5, 0, 2e-5), Vec3(-1e-5, 3e-5, 0)});
  sim.step();
  const std::vector<Vec3> x_loaded = {sim.state().x[0] - dt * sim.state().v[0],
                                      sim.state().x[1] - dt * sim.state().v[1]};
  const Vec3 n0 = (x_loaded[1] - x_loaded[0]).normalized();
  const Vec3 c = 0.5 * (x_loaded[0] + x_loaded[1]);
  auto measure = [&](const std::vector<Vec3>& x) {
    const State& s = sim.state();
    const Vec3 n = (x[1] - x[0]).normalized();
    const Vec3 f = s.f[1];
    // The pair's own moment on j: the torque minus the torque of the force about j's centre.
    const Vec3 moment = s.t[1] - (0.5 * (x[0] - x[1])).cross(f);
    return std::array<Real, 5>{f.norm(), std::abs(n.dot(f)), (f - n * n.dot(f)).norm(),
                               moment.norm(), s.t[1].norm()};
  };
  const auto ref = measure(x_loaded);
  const Vec3 any(0.3, 0.6, 0.8);
  Vec3 axis = which == Axis::Along ? n0 : which == Axis::Perpendicular ? n0.cross(any) : any;
  axis.normalize();
  // About a perpendicular axis the chord of a finite turn by phi is sin(phi) a x d: spinning at
  // sin(phi) / dt makes the leapfrog's contact-point motion exactly that of a rigid body.
  const Real spin = which == Axis::Perpendicular ? std::sin(phi) / dt : phi / dt;
  RotationDrift drift{0, 0, 0, 0, 0};
  std::vector<Vec3> x_prev = x_loaded;
  for (int k = 1; k <= steps; ++k) {
    const Eigen::AngleAxisd r(k * phi, axis);
    State& s = sim.state();
    std::vector<Vec3> x(2);
    for (int p = 0; p < 2; ++p) {
      x[p] = c + r * (x_loaded[p] - c);
      s.x[p] = x[p];
      s.v[p] = (x[p] - x_prev[p]) / dt;
      s.w[p] = spin * axis;
    }
    sim.step();
    const auto now = measure(x);
    Real* out[5] = {&drift.force, &drift.normal, &drift.shear, &drift.moment, &drift.torque};
    for (int q = 0; q < 5; ++q) *out[q] = std::max(*out[q], std::abs(now[q] - ref[q]) / ref[q]);
    x_prev = x;
  }
  return drift;
}

void expect_rotation_invariant(Axis which, const char* name, Real phi, int steps) {
  const RotationDrift d = rigid_rotation_drift(which, phi, steps);
  std::printf(
      "[measure] rigid rotation (%s axis) %.2g rad at %.0e rad/step: drift |F| %.2e, |Fn| %.2e,"
      " |Fs| %.2e, |M| %.2e, |T| %.2e\n",
      name, phi * steps, phi, d.force, d.normal, d.shear, d.moment, d.torque);
  EXPECT_LT(d.force, 1e-6);
  EXPECT_LT(d.normal, 1e-6);
  EXPECT_LT(d.shear, 1e-6);
  EXPECT_LT(d.moment, 1e-6);
  EXPECT_LT(d.torque, 1e-6);
}

// Half a radian in 1e-5 rad steps (a fast-spinning fragment turns ~1e-4 rad per step).
TEST(Simulation, RigidRotationAboutPerpendicularAxisChangesNoLoad) {
  expect_rotation_invariant(Axis::Perpendicular, "perpendicular", 1e-5, 50000);
}

TEST(Simulation, RigidSpinAboutBondAxisChangesNoLoad) {
  expect_rotation_invariant(Axis::Along, "bond", 1e-5, 50000);
}

// A rigid turn about an oblique axis: the bond frame tilts and spins at once. 0.1 rad in 1e-6 rad
// steps: an update that is objective to second order in the turn per step drifts by ~1e-9 here
// (O(phi^2) per radian, relative to a preload slip of 5e-5 D); one that is only first order
// drifts by O(phi) per radian (~1e-4 here) and fails.
TEST(Simulation, RigidRotationAboutObliqueAxisChangesNoLoad) {
  expect_rotation_invariant(Axis::Oblique, "oblique", 1e-6, 100000);
  const RotationDrift fine = rigid_rotation_drift(Axis::Oblique, 1e-5, 10000);
  const RotationDrift coarse = rigid_rotation_drift(Axis::Oblique, 1e-4, 1000);
  std::printf(
      "[measure] oblique rigid rotation 0.1 rad: shear drift %.2e at 1e-4 rad/step, %.2e at "
      "1e-5 rad/step (convergence order %.2f)\n",
      coarse.shear, fine.shear, std::log10(coarse.shear / fine.shear));
}

// ---------------------------------------------------------------------------------------------
// Lattice invariants

Simulation hcp_block(const Counts& n, Real dt, Damping damping = Damping::None) {
  const std::vector<Vec3> x = lattice_positions(Lattice::HCP, kD, n);
  Model m = build_model(x, std::vector<Real>(x.size(), kR), Material{}, 1e-6);
  StepSettings st = undamped(dt);
  st.damping = damping;
  return Simulation(std::move(m), x, st);
}

TEST(Simulation, LatticeForcesAndMomentsSumToZero) {
  Simulation sim = hcp_block({4, 4, 5}, 1e-7);
  Rng rng(7);
  const size_t n = sim.state().x.size();
  std::vector<Vec3> u(n), th(n);
  for (size_t p = 0; p < n; ++p) {
    u[p] = 2e-6 * Vec3(rng.symmetric(), rng.symmetric(), rng.symmetric());
    th[p] = 2e-4 * Vec3(rng.symmetric(), rng.symmetric(), rng.symmetric());
  }
  // Several steps so the incremental springs carry a history that rotates with the frames.
  for (int k = 0; k < 5; ++k) {
    impose(sim, u, th);
    const std::vector<Vec3> x = sim.state().x;
    sim.step();
    const State& s = sim.state();
    Vec3 f_sum = Vec3::Zero(), t_sum = Vec3::Zero();
    Real f_abs = 0, t_abs = 0;
    for (size_t p = 0; p < n; ++p) {
      f_sum += s.f[p];
      t_sum += s.t[p] + x[p].cross(s.f[p]);
      f_abs += s.f[p].norm();
      t_abs += s.t[p].norm() + x[p].cross(s.f[p]).norm();
    }
    ASSERT_GT(f_abs, 0);
    EXPECT_LT(f_sum.norm(), 1e-12 * f_abs) << "step " << k;
    EXPECT_LT(t_sum.norm(), 1e-12 * t_abs) << "step " << k;
  }
}

TEST(Simulation, UndampedLatticeConservesEnergy) {
  // 5 x 5 x 6 HCP block, no tools, random velocities and spins, at the default dt fraction.
  // Measured (see step_with_energy): the synchronised energy, whose value oscillates by a few
  // percent at this step (high modes carry 1/2 w^2 x^2 w^2 dt^2 / 4 extra), so its secular drift
  // is the change of its mean over the first and the last 1000 steps; and the leapfrog's
  // modified energy, which is conserved pointwise for a linear system. Both within 0.1 %.
  Simulation sim = hcp_block({5, 5, 6}, 1);
  const CriticalStep crit = critical_step(sim.model(), sim.state());
  sim.set_dt(RunOptions{}.dt_fraction * crit.dt);
  Rng rng(2024);
  State& s = sim.state();
  Vec3 mean = Vec3::Zero();
  for (size_t p = 0; p < s.v.size(); ++p) {
    s.v[p] = 1e-3 * Vec3(rng.symmetric(), rng.symmetric(), rng.symmetric());
    s.w[p] = 1e-3 / kR * Vec3(rng.symmetric(), rng.symmetric(), rng.symmetric());
    mean += s.v[p] / static_cast<Real>(s.v.size());
  }
  for (Vec3& v : s.v) v -= mean;  // no drift of the whole block
  const int steps = 10000, window = 1000;
  std::vector<EnergySample> e;
  e.reserve(steps);
  for (int k = 0; k < steps; ++k) e.push_back(step_with_energy(sim));
  auto window_mean = [&](int from, Real EnergySample::*f) {
    Real sum = 0;
    for (int k = from; k < from + window; ++k) sum += e[k].*f;
    return sum / window;
  };
  const Real sync_start = window_mean(0, &EnergySample::synchronised);
  const Real sync_end = window_mean(steps - window, &EnergySample::synchronised);
  Real mod_dev = 0, sync_dev = 0;
  for (const EnergySample& q : e) {
    mod_dev = std::max(mod_dev, std::abs(q.modified - e[0].modified) / e[0].modified);
    sync_dev = std::max(sync_dev, std::abs(q.synchronised - sync_start) / sync_start);
  }
  const Real drift = std::abs(sync_end - sync_start) / sync_start;
  std::printf(
      "[measure] energy, %zu particles, %d steps at %.2f dt_crit: window-mean drift of the "
      "synchronised energy %.2e; its largest excursion %.2e; modified-energy deviation %.2e\n",
      s.x.size(), steps, RunOptions{}.dt_fraction, drift, sync_dev, mod_dev);
  EXPECT_LT(drift, 1e-3);
  EXPECT_LT(mod_dev, 1e-3);
  EXPECT_EQ(s.broken_tension + s.broken_shear, 0);
}

// ---------------------------------------------------------------------------------------------
// Cantilever: a row of bonded spheres, the first held, a transverse tip force

// Closed form of the discrete chain (rigid spheres joined at the contact points by the bond
// springs; statically determinate): bond k carries the shear P and the moment P (n - k - 1/2) D,
// so the tip deflects by P D^2 / kb (n^3/3 - n/12) + n P / Ks for n bonds. The first term is
// Euler-Bernoulli with EI = kb D (a bond per pitch D) up to the factor 1 - 1/(4 n^2); the second
// is Timoshenko's shear deflection P L / (kappa G A) with kappa G A = Ks D.
Real chain_tip_deflection(const BondParams& b, int n, Real force) {
  return force * kD * kD / b.kb * (n * n * n / 3.0 - n / 12.0) + n * force / b.ks;
}

struct CantileverRun {
  Real tip, expected, euler_bernoulli, speed;
  bool intact;
};

// A row of 10 spheres, the root held, a transverse tip force, Cundall local damping at the
// default coefficient, `steps` steps at `fraction` of the critical step.
CantileverRun damped_cantilever(Real fraction, int steps) {
  const int count = 10, n = count - 1;
  std::vector<Vec3> x;
  for (int k = 0; k < count; ++k) x.emplace_back(k * kD, 0, 0);
  Model m = build_model(x, std::vector<Real>(count, kR), Material{}, 1e-6);
  EXPECT_EQ(m.bonds.size(), static_cast<size_t>(n));
  // The root sphere is held: no translation, no rotation.
  m.particles.inv_mass[0] = 0;
  m.particles.inv_inertia[0] = 0;
  // No external-force API: a tip force as "gravity" acting on a mass that only the tip has.
  // (Particles::mass enters only the weight and the kinetic energy; the dynamics use inv_mass.)
  const Real force = 0.05;  // [N]: tip rotation 5e-6 rad, root edge stress 1.5 % of sigma_n
  for (int k = 0; k < count; ++k) m.particles.mass[k] = 0;
  m.particles.mass[count - 1] = force;
  m.gravity = Vec3(0, 1, 0);
  const BondParams b = m.bonds[0];
  StepSettings st;
  st.damping = Damping::Local;
  st.local_damping = RunOptions{}.local_damping;
  Simulation sim(std::move(m), x, st);
  sim.set_dt(fraction * critical_step(sim.model(), sim.state()).dt);
  for (int k = 0; k < steps; ++k) sim.step();
  CantileverRun r;
  r.tip = sim.state().x[count - 1].y();
  r.expected = chain_tip_deflection(b, n, force);
  r.euler_bernoulli = force * std::pow(n * kD, 3) / (3 * b.kb * kD);
  r.speed = 0;
  for (const Vec3& v : sim.state().v) r.speed = std::max(r.speed, v.norm());
  r.intact = sim.state().broken_tension + sim.state().broken_shear == 0;
  for (const BondState& bs : sim.state().bonds) r.intact = r.intact && bs.secant == 1;
  return r;
}

// The full nonlinear step (incremental springs, frame rotation, local damping) comes to rest on
// the linear static solution: stiffness_product's K u = f is solved in test_critical_step.cpp
// and agrees with chain_tip_deflection to 1e-12.
TEST(Simulation, CantileverWithLocalDampingSettlesOnTheStaticDeflection) {
  const CantileverRun r = damped_cantilever(0.5, 20000);
  const Real err = std::abs(r.tip - r.expected) / r.expected;
  std::printf(
      "[measure] cantilever (dynamic, local damping, 0.5 dt_crit): tip %.6e m vs chain closed "
      "form %.6e m (error %.2e); vs Euler-Bernoulli EI = kb D %.6e m (error %.2e)\n",
      r.tip, r.expected, err, r.euler_bernoulli,
      std::abs(r.tip - r.euler_bernoulli) / r.euler_bernoulli);
  EXPECT_LT(err, 1e-4);
  EXPECT_LT(std::abs(r.tip - r.euler_bernoulli) / r.euler_bernoulli, 0.05);
  EXPECT_LT(r.speed, 1e-9);  // at rest
  EXPECT_TRUE(r.intact);
}

// Near the stability limit of the damped leapfrog (dt_crit / sqrt(1 + alpha), see
// test_critical_step.cpp): at 0.95 of it the cantilever still comes to rest on the static
// solution, with every bond intact.
TEST(Simulation, CantileverWithLocalDampingSettlesNearTheDampedCriticalStep) {
  const Real fraction = 0.95 / std::sqrt(1 + RunOptions{}.local_damping);
  const CantileverRun r = damped_cantilever(fraction, 20000);
  std::printf(
      "[measure] cantilever (dynamic, local damping, %.3f dt_crit): tip %.6e m vs %.6e m, "
      "bonds intact: %s\n",
      fraction, r.tip, r.expected, r.intact ? "yes" : "no");
  EXPECT_TRUE(r.intact);
  EXPECT_LT(std::abs(r.tip - r.expected) / r.expected, 1e-4);
}

}  // namespace
