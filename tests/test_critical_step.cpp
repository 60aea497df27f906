// The critical time step (dem/critical_step.h) and the linearised stiffness behind it: the
// Lanczos estimate against a dense eigen-solve, the Gershgorin bound, consistency of
// stiffness_product with the forces Simulation::step() computes, a cantilever solved statically
// against beam theory, and the run's behaviour just below and just above the estimate
// (docs/model.md 4.2), including the refusal and the divergence report of dem::simulate().
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "dem/critical_step.h"
#include "dem/model.h"
#include "dem/packing.h"
#include "dem/random.h"
#include "dem/scenes/scene.h"
#include "dem/simulate.h"
#include "dem/simulation.h"

namespace {

using namespace dem;

constexpr Real kD = 0.020, kR = kD / 2;

struct Block {
  std::vector<Vec3> x;
  Model model;
};

Block hcp_block(const Counts& n) {
  Block b;
  b.x = lattice_positions(Lattice::HCP, kD, n);
  b.model = build_model(b.x, std::vector<Real>(b.x.size(), kR), Material{}, 1e-6);
  return b;
}

// The dense stiffness K (6N x 6N, per particle: displacement then rotation) column by column.
Eigen::MatrixXd assemble_stiffness(const Model& m, const State& s) {
  const int n = 6 * m.particles.size();
  Eigen::MatrixXd k(n, n);
  Eigen::VectorXd e, y;
  for (int c = 0; c < n; ++c) {
    e = Eigen::VectorXd::Zero(n);
    e[c] = 1;
    stiffness_product(m, s, e, y);
    k.col(c) = y;
  }
  return k;
}

// Largest eigenvalue of M^-1/2 K M^-1/2, and its symmetry defect.
struct Spectrum {
  Real omega_max, omega_min2, asymmetry;
};
Spectrum dense_spectrum(const Model& m, const State& s) {
  const Eigen::MatrixXd k = assemble_stiffness(m, s);
  const int n = static_cast<int>(k.rows());
  Eigen::VectorXd w(n);
  for (Index i = 0; i < m.particles.size(); ++i) {
    w.segment<3>(6 * i).setConstant(std::sqrt(m.particles.inv_mass[i]));
    w.segment<3>(6 * i + 3).setConstant(std::sqrt(m.particles.inv_inertia[i]));
  }
  const Eigen::MatrixXd a = w.asDiagonal() * k * w.asDiagonal();
  const Eigen::VectorXd ev =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(a, Eigen::EigenvaluesOnly).eigenvalues();
  return {std::sqrt(ev.maxCoeff()), ev.minCoeff() / ev.maxCoeff(),
          (k - k.transpose()).norm() / k.norm()};
}

void check_estimate_against_dense(const Model& m, const State& s, const char* what) {
  const CriticalStep c = critical_step(m, s);
  const Spectrum sp = dense_spectrum(m, s);
  const Real err = std::abs(c.omega_lanczos - sp.omega_max) / sp.omega_max;
  std::printf(
      "[measure] %s: omega Lanczos %.6e, dense %.6e (error %.2e), Gershgorin %.6e (%.3f x); "
      "dt %.4e s, sqrt(m/Kn) / dt = %.3f\n",
      what, c.omega_lanczos, sp.omega_max, err, c.omega_gershgorin,
      c.omega_gershgorin / sp.omega_max, c.dt, c.dt_single_bond / c.dt);
  EXPECT_LT(sp.asymmetry, 1e-14);
  EXPECT_GT(sp.omega_min2, -1e-12);  // positive semi-definite
  EXPECT_LT(err, 0.005);
  EXPECT_GE(c.omega_gershgorin, sp.omega_max * (1 - 1e-12));  // a rigorous upper bound
  EXPECT_GE(c.omega_gershgorin, c.omega_lanczos);
  // The step used is not above the true critical step 2 / omega_max.
  EXPECT_LE(c.dt, 2 / sp.omega_max * (1 + 1e-12));
}

TEST(CriticalStep, LanczosMatchesDenseEigenSolveOnHcpBlock) {
  const Block b = hcp_block({4, 4, 4});
  check_estimate_against_dense(b.model, initial_state(b.model, b.x), "HCP 4x4x4");
}

TEST(CriticalStep, LanczosMatchesDenseEigenSolveWithTools) {
  // A small compression sample between its two plates: the tool contacts count (docs/model.md 4.2).
  CompressionScene c;
  c.a1 = 0.04;
  c.a2 = 0.035;
  c.height = 0.07;
  const SceneSetup setup = setup_compression(c);
  Model m = build_model(setup.x, setup.radius, Material{}, 1e-6);
  m.tools = setup.tools;
  const State s = initial_state(m, setup.x);
  check_estimate_against_dense(m, s, "compression sample with plates");
  // The plates stiffen the system: the step is shorter than without them.
  Model bare = m;
  bare.tools.clear();
  EXPECT_GT(critical_step(m, s).omega_lanczos,
            critical_step(bare, initial_state(bare, setup.x)).omega_lanczos);
}

TEST(CriticalStep, TwelveNeighboursShortenTheStepBy2To2Point6) {
  // docs/model.md 4.2: a single bond's sqrt(m / Kn) is about 2.3 times HCP's true critical step.
  for (const Counts& n : {Counts{5, 5, 6}, Counts{5, 5, 15}}) {
    const Block b = hcp_block(n);
    const CriticalStep c = critical_step(b.model, initial_state(b.model, b.x));
    const Real ratio = c.dt_single_bond / c.dt;
    std::printf(
        "[measure] HCP %dx%dx%d: sqrt(m/Kn) / dt_crit = %.3f, Gershgorin / Lanczos = %.3f\n", n[0],
        n[1], n[2], ratio, c.omega_gershgorin / c.omega_lanczos);
    EXPECT_GE(ratio, 2.0);
    EXPECT_LE(ratio, 2.6);
    EXPECT_GE(c.omega_gershgorin, c.omega_lanczos);
    const Real m = b.model.particles.mass[0], kn = b.model.bonds[0].kn;
    EXPECT_NEAR(c.dt_single_bond, std::sqrt(m / kn), 1e-12 * std::sqrt(m / kn));
  }
}

// The estimates are kept by their springs and masses: the same model again gets the same step,
// a stiffer one its own (sqrt(4) = 2 times shorter: omega scales as sqrt(E / rho)), and the
// first model's estimate is still what it was.
TEST(CriticalStep, AModelWithTheSameSpringsGetsTheSameEstimateAnotherItsOwn) {
  const Block b = hcp_block({3, 3, 4});
  Material stiff;
  stiff.youngs_modulus *= 4;
  const Model m4 = build_model(b.x, std::vector<Real>(b.x.size(), kR), stiff, 1e-6);
  const CriticalStep first = critical_step(b.model, initial_state(b.model, b.x));
  const CriticalStep four = critical_step(m4, initial_state(m4, b.x));
  const CriticalStep again = critical_step(b.model, initial_state(b.model, b.x));
  EXPECT_EQ(again.dt, first.dt);
  EXPECT_EQ(again.omega_lanczos, first.omega_lanczos);
  EXPECT_NEAR(four.dt, 0.5 * first.dt, 1e-9 * first.dt);
  Model lighter = b.model;  // the same springs, other masses: not the same system
  for (Real& m : lighter.particles.mass) m *= 0.25;
  for (Real& m : lighter.particles.inv_mass) m *= 4;
  for (Real& m : lighter.particles.inv_inertia) m *= 4;
  EXPECT_NEAR(critical_step(lighter, initial_state(lighter, b.x)).dt, 0.5 * first.dt,
              1e-9 * first.dt);
}

TEST(CriticalStep, StiffnessProductMatchesTheStepForces) {
  // Impose a small displacement u and rotation theta from the rest state through the leapfrog's
  // half-step velocities (v = u / dt, w = theta / dt, x = x0 + u): the forces of that step are
  // -K q to first order in q.
  Block b = hcp_block({4, 4, 4});
  const Real dt = 1e-7;
  StepSettings st;
  st.dt = dt;
  st.damping = Damping::None;
  Simulation sim(b.model, b.x, st);
  const Index n = b.model.particles.size();
  Eigen::VectorXd q(6 * n);
  Rng rng(99);
  for (int r = 0; r < 6 * n; ++r) q[r] = (r % 6 < 3 ? 1e-9 : 1e-7) * rng.symmetric();
  State& s = sim.state();
  for (Index i = 0; i < n; ++i) {
    s.v[i] = q.segment<3>(6 * i) / dt;
    s.w[i] = q.segment<3>(6 * i + 3) / dt;
    s.x[i] += q.segment<3>(6 * i);
  }
  Eigen::VectorXd kq;
  stiffness_product(b.model, initial_state(b.model, b.x), q, kq);
  sim.step();
  Eigen::VectorXd f(6 * n);
  for (Index i = 0; i < n; ++i) {
    f.segment<3>(6 * i) = sim.state().f[i];
    f.segment<3>(6 * i + 3) = sim.state().t[i];
  }
  const Real err = (f + kq).norm() / kq.norm();
  std::printf("[measure] |f_step + K q| / |K q| = %.2e\n", err);
  EXPECT_LT(err, 1e-6);
}

// ---------------------------------------------------------------------------------------------
// Cantilever, static: K u = f on a row of 10 bonded spheres, the first one's six DOFs held.

struct Cantilever {
  Model model;
  State state;
  BondParams bond;
  int bonds;
  Eigen::VectorXd solve(const Eigen::VectorXd& f_free) const {  // f and u without particle 0
    const Eigen::MatrixXd k = assemble_stiffness(model, state);
    const int n = static_cast<int>(k.rows());
    return k.bottomRightCorner(n - 6, n - 6).ldlt().solve(f_free);
  }
};

Cantilever make_cantilever(int count) {
  std::vector<Vec3> x;
  for (int k = 0; k < count; ++k) x.emplace_back(k * kD, 0, 0);
  Cantilever c;
  c.model = build_model(x, std::vector<Real>(count, kR), Material{}, 1e-6);
  c.state = initial_state(c.model, x);
  c.bond = c.model.bonds.at(0);
  c.bonds = static_cast<int>(c.model.bonds.size());
  EXPECT_EQ(c.bonds, count - 1);
  return c;
}

TEST(CriticalStep, CantileverStaticSolveMatchesBeamTheory) {
  const int count = 10, n = count - 1;
  const Cantilever c = make_cantilever(count);
  const BondParams& b = c.bond;
  const Real p = 1.0;               // [N]
  const int tip = 6 * (count - 2);  // the tip's first DOF in the free vector
  Eigen::VectorXd f = Eigen::VectorXd::Zero(6 * n);
  f[tip + 1] = p;  // transverse force along y
  const Eigen::VectorXd u = c.solve(f);
  const Real v_tip = u[tip + 1], theta_tip = u[tip + 5];

  // Three references, from the most to the least faithful to the discrete model:
  // (1) the discrete chain in closed form (rigid spheres, springs at the contact points): bond k
  //     carries the shear P and the moment P (n - k - 1/2) D, so
  //     v = P D^2 / kb (n^3/3 - n/12) + n P / Ks and theta = P D n^2 / (2 kb) exactly;
  // (2) Timoshenko: EI = kb D (a bond per pitch D), kappa G A = Ks D, L = n D:
  //     v = P L^3 / (3 EI) + P L / (kappa G A);
  // (3) Euler-Bernoulli, v = P L^3 / (3 EI), the shear-deformation-free limit. The shear term is
  //     3 kb / (Ks D^2 n^2) = 3 / (8 n^2) = 0.5 % of the bending term at n = 9, and the discrete
  //     correction -n/12 is -1 / (4 n^2) = -0.3 %: EB must agree within 5 %, Timoshenko within 0.5
  //     %.
  const Real chain = p * kD * kD / b.kb * (n * n * n / 3.0 - n / 12.0) + n * p / b.ks;
  const Real ei = b.kb * kD, kga = b.ks * kD, len = n * kD;
  const Real timoshenko = p * len * len * len / (3 * ei) + p * len / kga;
  const Real euler_bernoulli = p * len * len * len / (3 * ei);
  const Real e_chain = std::abs(v_tip - chain) / chain;
  const Real e_timo = std::abs(v_tip - timoshenko) / timoshenko;
  const Real e_eb = std::abs(v_tip - euler_bernoulli) / euler_bernoulli;
  std::printf(
      "[measure] cantilever static, n = %d bonds: tip %.6e m; chain closed form error %.2e, "
      "Timoshenko error %.2e, Euler-Bernoulli (EI = kb D) error %.2e\n",
      n, v_tip, e_chain, e_timo, e_eb);
  EXPECT_LT(e_chain, 1e-9);
  EXPECT_LT(e_timo, 0.005);
  EXPECT_LT(e_eb, 0.05);
  EXPECT_LT(std::abs(theta_tip - p * kD * n * n / (2 * b.kb)) / theta_tip, 1e-9);
  EXPECT_LT(std::abs(theta_tip - p * len * len / (2 * ei)) / theta_tip, 1e-9);  // EB exact here

  // Axial and torsional tip loads: n springs in series.
  f.setZero();
  f[tip] = p;
  EXPECT_LT(std::abs(c.solve(f)[tip] - n * p / b.kn) / (n * p / b.kn), 1e-9);
  f.setZero();
  f[tip + 3] = p * kD;  // torque about the axis
  EXPECT_LT(std::abs(c.solve(f)[tip + 3] - n * p * kD / b.kt) / (n * p * kD / b.kt), 1e-9);
}

// ---------------------------------------------------------------------------------------------
// Running just below and just above the estimate

struct RunOutcome {
  Real e0;           // initial kinetic energy [J]
  Real max_energy;   // largest synchronised energy 1/2 m v(t)^2 + U(t) [J]
  Real max_kinetic;  // largest half-step kinetic energy [J]
  int steps;
};

// Undamped (or damped) intact block, random velocities and spins, `steps` steps at fraction x
// dt_crit. The energy is measured at the times the forces were evaluated: the bonds' energy at
// x(t) with the spring history at t, and the kinetic energy of v(t) = (v(t-dt/2) + v(t+dt/2)) / 2.
RunOutcome run_block(const Counts& counts, Real fraction, int steps,
                     Damping damping = Damping::None) {
  const Block b = hcp_block(counts);
  StepSettings st;
  st.damping = damping;
  Simulation sim(b.model, b.x, st);
  const CriticalStep c = critical_step(sim.model(), sim.state());
  sim.set_dt(fraction * c.dt);
  Rng rng(31);
  State& s = sim.state();
  for (size_t p = 0; p < s.v.size(); ++p) {
    s.v[p] = 1e-3 * Vec3(rng.symmetric(), rng.symmetric(), rng.symmetric());
    s.w[p] = 1e-3 / kR * Vec3(rng.symmetric(), rng.symmetric(), rng.symmetric());
  }
  const Particles& pp = sim.model().particles;
  RunOutcome out{sim.kinetic_energy(), 0, 0, 0};
  for (int k = 0; k < steps; ++k) {
    const std::vector<Vec3> x = s.x, v = s.v, w = s.w;
    sim.step();
    Real e = 0;
    for (Index i = 0; i < pp.size(); ++i)
      e += 0.125 * (pp.mass[i] * (v[i] + s.v[i]).squaredNorm() +
                    (w[i] + s.w[i]).squaredNorm() / pp.inv_inertia[i]);
    const std::vector<BondState>& bonds = sim.state().bonds;  // the history after the step
    for (size_t q = 0; q < b.model.bonds.size(); ++q) {
      const BondParams& p = b.model.bonds[q];
      const BondState& bs = bonds[q];
      if (bs.broken) continue;
      const Real ext = (x[p.j] - x[p.i]).norm() - p.length0;
      e += 0.5 * (ext > 0 ? bs.secant : 1) * p.kn * ext * ext +
           0.5 * bs.secant *
               (bs.shear.squaredNorm() / p.ks + bs.bend.squaredNorm() / p.kb +
                bs.twist * bs.twist / p.kt);
    }
    const Real ke = sim.kinetic_energy();
    out.max_kinetic = std::max(out.max_kinetic, ke);
    out.max_energy = std::max(out.max_energy, e);
    out.steps = k + 1;
    if (!std::isfinite(ke) || ke > 1e6 * out.e0) break;
  }
  return out;
}

TEST(CriticalStep, StableAt95PercentDivergesAt115Percent) {
  const Counts n{5, 5, 6};
  const RunOutcome below = run_block(n, 0.95, 3000);
  const RunOutcome above = run_block(n, 1.15, 3000);
  std::printf(
      "[measure] 0.95 dt_crit: max energy / initial %.3f over %d steps; 1.15 dt_crit: "
      "kinetic energy x%.3g after %d steps\n",
      below.max_energy / below.e0, below.steps, above.max_kinetic / above.e0, above.steps);
  EXPECT_EQ(below.steps, 3000);
  EXPECT_LT(below.max_energy, 2 * below.e0);
  EXPECT_GT(above.max_kinetic, 100 * above.e0);
}

// Cundall local damping scales the out-of-balance force by (1 + alpha) whenever the motion is
// away from equilibrium, which acts as a stiffness 1 + alpha times larger: the stable step of the
// damped leapfrog is dt_crit / sqrt(1 + alpha) (for a single oscillator the limit is
// omega dt = 2 / sqrt(1.7) = 1.53 at alpha = 0.7). Same bracket as the undamped test.
TEST(CriticalStep, LocalDampingShortensTheCriticalStepBySqrtOnePlusAlpha) {
  const Real alpha = RunOptions{}.local_damping;
  const Real scale = 1 / std::sqrt(1 + alpha);
  const RunOutcome below = run_block({5, 5, 6}, 0.95 * scale, 3000, Damping::Local);
  const RunOutcome above = run_block({5, 5, 6}, 1.15 * scale, 3000, Damping::Local);
  std::printf(
      "[measure] local damping %.2f: max energy / initial %.3g at 0.95 dt_crit / sqrt(1 + a), "
      "kinetic energy x%.3g at 1.15 dt_crit / sqrt(1 + a)\n",
      alpha, below.max_energy / below.e0, above.max_kinetic / above.e0);
  EXPECT_EQ(below.steps, 3000);
  EXPECT_LT(below.max_energy, 1.1 * below.e0);  // damped: the energy only decays
  EXPECT_GT(above.max_kinetic, 100 * above.e0);
}

// So a damped run must take its step as a fraction of dt_crit / sqrt(1 + alpha).
TEST(CriticalStep, SimulateWithLocalDampingStepsBelowTheDampedCriticalStep) {
  CompressionScene c;
  c.a1 = 0.06;
  c.a2 = 0.055;
  c.height = 0.1;
  const SceneSetup setup = setup_compression(c);
  Model m = build_model(setup.x, setup.radius, Material{}, 1e-6);
  m.tools = setup.tools;
  const Real dt_undamped = critical_step(m, initial_state(m, setup.x)).dt;
  RunOptions opt;  // Damping::Local, alpha 0.7, dt_fraction 0.8
  opt.max_steps = 10;
  const Result r = simulate(c, Material{}, opt);
  const Real limit = dt_undamped / std::sqrt(1 + opt.local_damping);
  std::printf(
      "[measure] simulate(), local damping: dt = %.4g s, damped critical step %.4g s (%.3f x), "
      "reported dt_critical %.4g s\n",
      r.dt, limit, r.dt / limit, r.dt_critical);
  EXPECT_LE(r.dt, limit);
  EXPECT_NEAR(r.dt, opt.dt_fraction * r.dt_critical, 1e-12 * r.dt);
  // Undamped runs keep the undamped critical step.
  opt.damping = Damping::None;
  const Result u = simulate(c, Material{}, opt);
  EXPECT_NEAR(u.dt_critical, dt_undamped, 1e-12 * dt_undamped);
  EXPECT_NEAR(u.dt, opt.dt_fraction * dt_undamped, 1e-12 * dt_undamped);
}

// ---------------------------------------------------------------------------------------------
// dem::simulate() above the critical step

CompressionScene small_compression() {
  CompressionScene c;
  c.a1 = 0.06;
  c.a2 = 0.055;
  c.height = 0.1;
  return c;
}

TEST(CriticalStep, SimulateRefusesAnOvercriticalStep) {
  RunOptions opt;
  opt.dt_fraction = 1.5;
  try {
    simulate(small_compression(), Material{}, opt);
    ADD_FAILURE() << "no ParameterError";
  } catch (const ParameterError& e) {
    EXPECT_EQ(e.field, "dt_fraction");
    EXPECT_EQ(e.value, 1.5);
    EXPECT_NE(std::string(e.what()).find("dt_fraction"), std::string::npos) << e.what();
  }
}

bool all_finite(const std::vector<Real>& v) {
  for (Real x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

TEST(CriticalStep, SimulateReportsDivergenceOfAForcedOvercriticalStep) {
  RunOptions opt;
  opt.dt_fraction = 1.5;
  opt.allow_overcritical = true;
  const Result r = simulate(small_compression(), Material{}, opt);
  std::printf("[measure] forced dt_fraction 1.5: status %s at step %lld, peak %.3g N: %s\n",
              to_string(r.status), static_cast<long long>(r.failed_step), r.peak_force,
              r.message.c_str());
  EXPECT_EQ(r.status, Status::Diverged);
  EXPECT_GT(r.failed_step, 0);
  EXPECT_NE(r.message.find("step"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find(std::to_string(r.failed_step)), std::string::npos) << r.message;
  for (const auto* v :
       {&r.curve.time, &r.curve.displacement, &r.curve.force, &r.curve.stress, &r.curve.strain})
    EXPECT_TRUE(all_finite(*v));
  for (Real x : {r.peak_force, r.peak_stress, r.strain_at_peak, r.deflection_at_peak, r.modulus,
                 r.work_input, r.kinetic_energy, r.strain_energy, r.dt, r.dt_critical})
    EXPECT_TRUE(std::isfinite(x)) << x;
  for (const BreakEvent& b : r.breaks)
    EXPECT_TRUE(std::isfinite(b.position.norm()) && std::isfinite(b.time));
  EXPECT_NEAR(r.dt / r.dt_critical, 1.5, 1e-12);
}

TEST(CriticalStep, DivergedRunKeepsNothingFromAfterTheLastHealthyCheck) {
  // simulate.cpp truncates the curve to the last passed divergence check ("nothing recorded
  // after the last healthy check may reach the output"); the peak (and what derives from it:
  // peak_stress, deflection_at_peak, strain_at_peak) must obey the same rule, or a blow-up's
  // garbage peak is reported as the sample's strength.
  RunOptions opt;
  opt.dt_fraction = 1.5;
  opt.allow_overcritical = true;
  const Result r = simulate(small_compression(), Material{}, opt);
  ASSERT_EQ(r.status, Status::Diverged);
  Real curve_max = 0;
  for (Real f : r.curve.force) curve_max = std::max(curve_max, f);
  std::printf(
      "[measure] diverged run: peak %.4g N, curve max %.4g N over %zu samples, %zu breaks\n",
      r.peak_force, curve_max, r.curve.force.size(), r.breaks.size());
  EXPECT_LE(r.peak_force, curve_max);
}

TEST(CriticalStep, SimulateReportsDivergenceWithSparseChecks) {
  // check_every may be up to 1e5 steps; a blow-up that breaks bonds and drops the load between
  // two checks must still end as Diverged, never as a completed measurement.
  RunOptions opt;
  opt.dt_fraction = 1.5;
  opt.allow_overcritical = true;
  opt.check_every = 1000;
  const Result r = simulate(small_compression(), Material{}, opt);
  std::printf(
      "[measure] forced dt_fraction 1.5, check_every 1000: status %s, peak %.3g MPa, %zu breaks\n",
      to_string(r.status), r.peak_stress / 1e6, r.breaks.size());
  EXPECT_EQ(r.status, Status::Diverged) << r.message;
}

}  // namespace
