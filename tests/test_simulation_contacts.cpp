// The stepping machinery after breakage (dem/simulation.h): a tensile break and the frictional
// contact that follows, contacts between loose and intact neighbours, the tools' shear springs,
// the energy balance with the tools, and determinism of dem::simulate(). Kinematics are
// prescribed as tests/simulation_helpers.h says.
#include <gtest/gtest.h>

#include "tests/simulation_helpers.h"

namespace {

using namespace dem;
using namespace simtest;

// ---------------------------------------------------------------------------------------------
// Tensile break and the frictional contact that follows (docs/model.md 2.3)

// The bond of a pair held at extension u (along z) while sphere j slides along x at a steady
// rate until the bond breaks; returns the break (mode and step) and the tally.
struct SlideBreak {
  std::vector<BreakEvent> breaks;
  Index tension = 0, shear = 0, shear_softened = 0;
  Real slide_at_break = 0;  // [m]
};
SlideBreak slide_until_break(Real extension) {
  Simulation sim = pair_simulation(Vec3::UnitZ(), 1e-8);
  const BondParams p = sim.model().bonds[0];
  const Real du = p.u0 / 200, ds = p.u0 / 500;  // per step; A sigma_s^b / Ks = u0 here
  Real u = 0, slide = 0;
  while (u < extension) {  // up to the held extension first, without sliding
    u = std::min(extension, u + du);
    place(sim, {Vec3::Zero(), Vec3(0, 0, kD + u)});
    sim.step();
  }
  for (int k = 0; k < 4000 && sim.breaks().empty(); ++k) {  // then sliding along x
    slide += ds;
    place(sim, {Vec3::Zero(), Vec3(slide, 0, kD + u)});
    sim.state().v[1] = Vec3(ds / sim.settings().dt, 0, 0);
    sim.step();
  }
  const State& st = sim.state();
  return {sim.breaks(), st.broken_tension, st.broken_shear, st.broken_shear_softened, slide};
}

// The mode tally (docs/model.md 2.2): a bond sheared off undamaged breaks in shear; one softened
// in tension first (u0 < u < u_max, held) and then sheared off breaks by the shear criterion
// too, and is counted apart as softened in tension.
TEST(Simulation, ABondSoftenedInTensionThatFailsInShearIsCountedApart) {
  const BondParams p = pair_simulation(Vec3::UnitZ(), 1e-8).model().bonds[0];
  const SlideBreak undamaged = slide_until_break(0);
  ASSERT_EQ(undamaged.breaks.size(), 1u);
  EXPECT_EQ(undamaged.breaks[0].mode, BreakMode::Shear);
  EXPECT_EQ(undamaged.shear, 1);
  EXPECT_EQ(undamaged.shear_softened, 0);
  EXPECT_EQ(undamaged.tension, 0);
  const SlideBreak softened = slide_until_break(0.5 * (p.u0 + p.u_max));
  ASSERT_EQ(softened.breaks.size(), 1u);
  // Held below u_max, the tension criterion never fired: the slide broke it, by the shear
  // criterion, near the slip of the intact bond (its strength and its Ks fall together, 2.1).
  EXPECT_GT(softened.slide_at_break, 0);
  EXPECT_NEAR(softened.slide_at_break / undamaged.slide_at_break, 1, 0.2);
  EXPECT_EQ(softened.breaks[0].mode, BreakMode::Shear);
  EXPECT_EQ(softened.shear, 1);
  EXPECT_EQ(softened.shear_softened, 1);
  EXPECT_EQ(softened.tension, 0);
}

TEST(Simulation, TensileBreakIsRecordedThenOnlyCompressionAndFrictionRemain) {
  const Vec3 n = Vec3::UnitZ();
  Simulation sim = pair_simulation(n, 1e-8);
  const BondParams p = sim.model().bonds[0];
  // Drive the extension monotonically with prescribed positions.
  const Real du = p.u_max / 1000;
  Step break_step = -1;
  Real z_break = 0;
  for (int k = 1; k <= 1100 && break_step < 0; ++k) {
    place(sim, {Vec3::Zero(), (kD + k * du) * n});
    sim.step();
    if (!sim.breaks().empty()) {
      break_step = sim.state().step - 1;
      z_break = kD + k * du;
      EXPECT_GE(k * du, p.u_max * (1 - 1e-12));  // at u_max, not before
      EXPECT_LT(k * du, p.u_max + 1.01 * du);
    }
    if (k * du < p.u_max * (1 - 1e-9)) {
      ASSERT_TRUE(sim.breaks().empty()) << k;
    }
  }
  ASSERT_EQ(sim.breaks().size(), 1u);
  const BreakEvent& ev = sim.breaks()[0];
  EXPECT_EQ(ev.mode, BreakMode::Tension);
  EXPECT_EQ(ev.bond, 0);
  EXPECT_EQ(ev.step, break_step);
  EXPECT_NEAR(ev.position.z(), 0.5 * z_break, 1e-15);  // the bond centre
  EXPECT_EQ(sim.state().broken_tension, 1);
  EXPECT_EQ(sim.state().broken_shear, 0);
  EXPECT_TRUE(sim.state().bonds[0].broken);
  EXPECT_EQ(sim.loose_particles(), 2);
  ASSERT_EQ(sim.state().contacts.size(), 1u);
  EXPECT_TRUE(sim.state().contacts[0].from_bond);
  EXPECT_EQ(sim.state().contacts[0].rest, p.length0);

  // Apart: no force at all (no cohesion).
  for (Real gap : {1e-6, 1e-9}) {
    place(sim, {Vec3::Zero(), (kD + gap) * n});
    sim.step();
    EXPECT_EQ(sim.state().f[1].norm(), 0) << gap;
    EXPECT_EQ(sim.state().contacts[0].shear.norm(), 0) << gap;
  }
  // Pushed together: Kn x overlap, repulsive.
  const Real overlap = 1e-6;
  place(sim, {Vec3::Zero(), (kD - overlap) * n});
  sim.step();
  EXPECT_LT((sim.state().f[1] - p.kn * overlap * n).norm(), 1e-9 * p.kn * overlap);
  EXPECT_LT((sim.state().f[0] + sim.state().f[1]).norm(), 1e-12 * p.kn * overlap);

  // Sliding under that overlap: |Fs| grows with Ks, then stays at mu Fn.
  const Real fn = p.kn * overlap, mu = Material{}.mu;
  const Real ds = mu * fn / p.ks / 20;
  for (int k = 1; k <= 60; ++k) {
    impose(sim, {Vec3::Zero(), Vec3(ds, 0, 0)}, {Vec3::Zero(), Vec3::Zero()});
    // Keep the overlap: move j along x only, at the same height.
    sim.state().x[1].z() = kD - overlap;
    sim.state().x[0] = Vec3::Zero();
    sim.state().v[0].setZero();
    const Vec3 xj = sim.state().x[1];
    sim.step();
    const Vec3 nn = xj.normalized();
    const Vec3 f = sim.state().f[1];
    const Vec3 fs = f - nn * nn.dot(f);
    EXPECT_LE(fs.norm(), mu * nn.dot(f) * (1 + 1e-9)) << k;
    if (k > 25) {
      EXPECT_NEAR(fs.norm(), mu * nn.dot(f), 1e-6 * mu * fn) << k;
    }
    EXPECT_LT(fs.x(), 0) << k;  // opposes the slip
  }
}

TEST(Simulation, LooseParticleFindsANonBondedNeighbour) {
  // A and B bonded, C alone two diameters away. Once A-B breaks, B is "loose" and the contact
  // search must give it a frictional contact with C when they overlap.
  const std::vector<Vec3> x{Vec3::Zero(), Vec3(kD, 0, 0), Vec3(kD, 3 * kD, 0)};
  Model m = build_model(x, {kR, kR, kR}, Material{}, 1e-6);
  ASSERT_EQ(m.bonds.size(), 1u);
  const BondParams p = m.bonds[0];
  Simulation sim(std::move(m), x, undamped(1e-8));
  place(sim, {x[0], x[1] + 1.01 * p.u_max * Vec3::UnitX(), x[2]});
  sim.step();
  ASSERT_EQ(sim.loose_particles(), 2);
  const Real overlap = 1e-6;
  for (int k = 0; k < 3; ++k) {  // B next to C, overlapping; C stays put
    place(sim, {x[0], x[2] - (kD - overlap) * Vec3::UnitY(), x[2]});
    sim.step();
  }
  EXPECT_LT((sim.state().f[2] - p.kn * overlap * Vec3::UnitY()).norm(), 1e-9 * p.kn * overlap);
  EXPECT_LT((sim.state().f[1] + sim.state().f[2]).norm(), 1e-12 * p.kn * overlap);
}

TEST(Simulation, IntactNeighboursWithoutABondCollide) {
  // Two spheres 0.05 D apart: too far for a bond, close enough to meet (a random packing has
  // such pairs while every bond holds). Moving towards each other at v0, undamped, they must
  // collide elastically: a linear contact returns each with -v0 after half a period
  // pi sqrt(m / (2 Kn)), the largest overlap being 2 v0 sqrt(m / (2 Kn)).
  const std::vector<Vec3> x{Vec3::Zero(), Vec3(1.05 * kD, 0, 0)};
  Model m = build_model(x, {kR, kR}, Material{}, 1e-6);
  ASSERT_EQ(m.bonds.size(), 0u);
  const Real kn = m.pair_kn(kR, kR), mass = m.particles.mass[0];
  const Real period = 2 * kPi * std::sqrt(0.5 * mass / kn), dt = period / 400;
  Simulation sim(std::move(m), x, undamped(dt));
  EXPECT_EQ(sim.loose_particles(), 2);
  const Real v0 = 0.05;
  sim.state().v = {v0 * Vec3::UnitX(), -v0 * Vec3::UnitX()};
  const Real closing = 0.05 * kD / (2 * v0);
  Real deepest = 0;
  for (Real t = 0; t < closing + period; t += dt) {
    sim.step();
    deepest = std::max(deepest, kD - (sim.state().x[1] - sim.state().x[0]).norm());
  }
  EXPECT_LT(rel_err(sim.state().v[0].x(), -v0), 1e-3);
  EXPECT_LT(rel_err(sim.state().v[1].x(), v0), 1e-3);
  EXPECT_LT(rel_err(deepest, 2 * v0 * std::sqrt(0.5 * mass / kn)), 1e-2);
}

TEST(Simulation, BrokenBondContactKeepsTheBondStiffness) {
  // docs/model.md 2.3: after breakage, a linear contact "with the same Kn". With the mean-radius
  // disk rule and unequal spheres the bond's Kn = E pi ((Ra + Rb) / 2)^2 / (Ra + Rb) differs from
  // the min-radius value; the contact must use the bond's.
  Material mat;
  mat.bond_radius = BondRadiusRule::Mean;
  const Real ra = 0.010, rb = 0.006;
  const std::vector<Vec3> x{Vec3::Zero(), Vec3(ra + rb, 0, 0)};
  Model m = build_model(x, {ra, rb}, mat, 1e-6);
  ASSERT_EQ(m.bonds.size(), 1u);
  const BondParams p = m.bonds[0];
  Simulation sim(std::move(m), x, undamped(1e-8));
  place(sim, {x[0], x[1] + 1.01 * p.u_max * Vec3::UnitX()});
  sim.step();
  ASSERT_TRUE(sim.state().bonds[0].broken);
  const Real overlap = 1e-7;
  place(sim, {x[0], x[1] - overlap * Vec3::UnitX()});
  sim.step();
  EXPECT_NEAR(sim.state().f[1].x(), p.kn * overlap, 1e-9 * p.kn * overlap);
}

TEST(Simulation, StrainEnergyCountsCompressedBrokenContacts) {
  // simulation.h documents strain_energy() as "bonds (damaged secant) + contacts' normal
  // springs": a broken bond pushed together stores 1/2 Kn overlap^2.
  const Vec3 n = Vec3::UnitX();
  Simulation sim = pair_simulation(n, 1e-8);
  const BondParams p = sim.model().bonds[0];
  place(sim, {Vec3::Zero(), (kD + 1.01 * p.u_max) * n});
  sim.step();
  ASSERT_TRUE(sim.state().bonds[0].broken);
  const Real overlap = 1e-6;
  place(sim, {Vec3::Zero(), (kD - overlap) * n});
  EXPECT_NEAR(sim.strain_energy(), 0.5 * p.kn * overlap * overlap, 1e-9 * p.kn * overlap * overlap);
}

// ---------------------------------------------------------------------------------------------
// Determinism of the forward function

std::uint64_t fnv1a(std::uint64_t h, const void* data, size_t bytes) {
  const auto* c = static_cast<const unsigned char*>(data);
  for (size_t k = 0; k < bytes; ++k) h = (h ^ c[k]) * 0x100000001b3ull;
  return h;
}

std::uint64_t result_hash(const Result& r) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const auto* v :
       {&r.curve.time, &r.curve.displacement, &r.curve.force, &r.curve.stress, &r.curve.strain})
    h = fnv1a(h, v->data(), v->size() * sizeof(Real));
  h = fnv1a(h, &r.peak_force, sizeof r.peak_force);
  h = fnv1a(h, &r.peak_stress, sizeof r.peak_stress);
  h = fnv1a(h, &r.steps, sizeof r.steps);
  for (const BreakEvent& b : r.breaks) {
    h = fnv1a(h, &b.step, sizeof b.step);
    h = fnv1a(h, &b.bond, sizeof b.bond);
    h = fnv1a(h, &b.mode, sizeof b.mode);
    h = fnv1a(h, b.position.data(), 3 * sizeof(Real));
  }
  return h;
}

CompressionScene small_compression() {
  CompressionScene c;
  c.a1 = 0.06;
  c.a2 = 0.055;
  c.height = 0.1;  // 3 x 3 x 7 spheres
  return c;
}

TEST(Simulation, ToolShearSpringTurnsWithTheNormalOfARollingSphere) {
  // A sphere rolls without slip a quarter turn around a fixed cylinder (axis z) in 200 steps,
  // its kinematics imposed (infinite mass and inertia); the stuck shear spring it started with
  // must turn with the contact normal and keep its magnitude. (Projecting the spring on the new
  // tangent plane instead loses a factor cos(dphi) per step, 0.6 % over the quarter turn.)
  const Real rc = 0.03, overlap = 1e-6, rho = rc + kR - overlap, dt = 1e-6;
  const int steps = 200;
  const Real dphi = 0.5 * kPi / steps;
  const auto at = [&](Real phi) { return Vec3(std::cos(phi), std::sin(phi), 0); };
  const auto tangent = [&](Real phi) { return Vec3(-std::sin(phi), std::cos(phi), 0); };
  Model m = build_model({rho * at(0)}, {kR}, Material{}, 1e-6);
  m.particles.inv_mass[0] = m.particles.inv_inertia[0] = 0;
  m.tools.push_back(Cylinder{Vec3::Zero(), Vec3::UnitZ(), rc, Vec3::Zero()});
  const Real f0 = 0.5 * m.mu_wall * m.particles.kn_wall[0] * overlap;  // below Coulomb: stuck
  Simulation sim(std::move(m), {rho * at(0)}, undamped(dt));
  State& s = sim.state();
  s.tool_contacts[0][0] = ToolContact{f0 * tangent(0), at(0), true};
  Real worst_magnitude = 0, worst_direction = 0;
  for (int k = 1; k <= steps; ++k) {
    const Real phi = k * dphi;
    // x(t) on the circle, the half-step velocity that brought it there, and the spin that
    // leaves the mid-step contact point at rest: v = R w x n_mid, |n_mid| = cos(dphi / 2).
    s.x[0] = rho * at(phi);
    s.v[0] = rho * (at(phi) - at(phi - dphi)) / dt;
    s.w[0] = s.v[0].norm() / (kR * std::cos(0.5 * dphi)) * Vec3::UnitZ();
    sim.step();
    const Vec3 shear = s.tool_contacts[0][0].shear;
    worst_magnitude = std::max(worst_magnitude, std::abs(shear.norm() - f0) / f0);
    worst_direction = std::max(worst_direction, (shear - f0 * tangent(phi)).norm() / f0);
  }
  std::printf(
      "[measure] rolling a quarter turn: spring magnitude defect %.2e, direction defect %.2e\n",
      worst_magnitude, worst_direction);
  EXPECT_LT(worst_magnitude, 1e-9);
  EXPECT_LT(worst_direction, 1e-4);
}

TEST(Simulation, EnergyBalanceClosesWithTheToolSprings) {
  // Undamped, elastic (bonds too strong to soften) compression of a small block to 0.1 mm: the
  // work of the plates is all held as kinetic energy and strain energy of the bonds and of the
  // plates' contact springs, which hold 38 % of it here. The leapfrog's work and energy differ
  // by O(1 / steps): 2000 steps (a quarter of the default approach speed).
  Material mat;
  mat.sigma_n = mat.sigma_s = 1e9;
  RunOptions opt;
  opt.damping = Damping::None;
  opt.max_displacement = 1e-4;
  CompressionScene scene = small_compression();
  scene.approach_speed = 0.0125;
  scene.speed_scaling = SpeedScaling::None;  // the speeds as given, not scaled to the strong bonds
  const Result r = simulate(scene, mat, opt);
  EXPECT_EQ(r.broken_tension + r.broken_shear, 0);
  ASSERT_GT(r.work_input, 0);
  const Real held = r.kinetic_energy + r.strain_energy;
  std::printf(
      "[measure] undamped compression: work %.6e J, kinetic %.6e J + strain %.6e J, "
      "balance error %.2e\n",
      r.work_input, r.kinetic_energy, r.strain_energy, (held - r.work_input) / r.work_input);
  EXPECT_LT(std::abs(held - r.work_input), 1e-3 * r.work_input);
}

TEST(Simulation, SimulateIsDeterministicAndThreadSafe) {
  const CompressionScene scene = small_compression();
  const Material mat;
  const RunOptions opt;
  const Result a = simulate(scene, mat, opt);
  ASSERT_EQ(a.status, Status::Ok) << a.message;
  EXPECT_GT(a.breaks.size(), 0u);
  EXPECT_GT(a.curve.force.size(), 10u);
  const Result b = simulate(scene, mat, opt);
  EXPECT_EQ(result_hash(a), result_hash(b));
  EXPECT_EQ(a.breaks.size(), b.breaks.size());
  // Side by side on two threads: the same bits (no shared state).
  Result c, d;
  std::thread t1([&] { c = simulate(scene, mat, opt); });
  std::thread t2([&] { d = simulate(scene, mat, opt); });
  t1.join();
  t2.join();
  EXPECT_EQ(result_hash(c), result_hash(a));
  EXPECT_EQ(result_hash(d), result_hash(a));
  std::printf(
      "[measure] small compression: %d particles, %lld steps, peak %.4g MPa, %zu breaks, "
      "hash %016llx\n",
      a.particles, static_cast<long long>(a.steps), a.peak_stress / 1e6, a.breaks.size(),
      static_cast<unsigned long long>(result_hash(a)));
  // A different seed with jitter changes the result (the hash is sensitive).
  Material jittered = mat;
  jittered.position_jitter = 0.001;
  EXPECT_NE(result_hash(simulate(scene, jittered, opt)), result_hash(a));
}

}  // namespace
