// Seeded property tests of the interaction laws (dem/bond_law.h, dem/contact_law.h) and of the
// pair and tool loads Simulation::step() applies, on thousands of random kinematics drawn across
// the hard cases' parameter ranges (alpha 0.02-50, mu_b 0-1, bond strengths 0.01-100 MPa,
// E 0.05-20 GPa, Ks/Kn 0.01-1, Kns/Kn 0.05-10, unequal radii, both bond-radius rules).
// test_bond_law.cpp checks the laws against closed forms on hand-made steps; here the same laws
// meet random walks that soften, unload, twist, tilt and break, and must keep their invariants:
//   - every load and every history variable finite;
//   - damage never decreases (u_hist never falls, the secant 1 - omega never rises);
//   - the beam-theory edge stress of Eq. 1 never exceeds sigma_n^b (the softening envelope);
//   - a surviving bond's shear stress never exceeds the Mohr-Coulomb limit of Eqs. 3, 8;
//   - a broken bond carries nothing, and the contact it leaves never pulls (no cohesion) and
//     never exceeds the Coulomb limit mu Fn; the same for tool contacts;
//   - loads are objective: a rigidly rotated walk gives the rotated loads, a rotated and
//     translated pair of particles gives the rotated forces and moments;
//   - pair loads are equal and opposite, with no net moment about any point.
// Every generator is a splitmix64 stream with a fixed seed, so a failure names a reproducible
// case (walk and step).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "dem/model.h"
#include "dem/random.h"
#include "dem/simulation.h"
#include "tests/scalar_law.h"

namespace {

using namespace dem;
using Mat3 = Eigen::Matrix3d;

Real log_uniform(Rng& rng, Real lo, Real hi) {
  return lo * std::pow(hi / lo, rng.uniform());
}
Vec3 random_vec(Rng& rng, Real scale) {
  return scale * Vec3(rng.symmetric(), rng.symmetric(), rng.symmetric());
}
Vec3 random_unit(Rng& rng) {
  for (;;) {
    const Vec3 v = random_vec(rng, 1);
    const Real n = v.norm();
    if (n > 0.1 && n <= 1) return v / n;
  }
}
Mat3 random_rotation(Rng& rng) {
  return Eigen::AngleAxisd(kPi * rng.uniform(), random_unit(rng)).toRotationMatrix();
}
bool finite(const Vec3& v) {
  return std::isfinite(v.squaredNorm());
}

// A material drawn across the hard-case ranges (log-uniform where the range spans decades).
Material random_material(Rng& rng) {
  Material m;
  m.youngs_modulus = log_uniform(rng, 0.05e9, 20e9);
  m.density = log_uniform(rng, 100, 10000);
  m.sigma_n = log_uniform(rng, 0.01e6, 100e6);
  m.sigma_s = m.sigma_n * log_uniform(rng, 0.02, 50);
  m.mu_b = rng.uniform();
  m.mu = rng.uniform();
  m.mu_wall = rng.uniform();
  m.ks_over_kn = log_uniform(rng, 0.01, 1);
  m.kns_over_kn = log_uniform(rng, 0.05, 10);
  m.bond_radius = rng.uniform() < 0.5 ? BondRadiusRule::Min : BondRadiusRule::Mean;
  return m;
}

struct RandomPair {
  Material material;
  Real ri, rj;
  Vec3 normal;  // i -> j at generation
  Model model;  // two particles, one bond
};

// Two touching spheres of unequal radii (ratio up to 2) with a random orientation.
RandomPair random_pair(Rng& rng) {
  RandomPair p;
  p.material = random_material(rng);
  p.ri = log_uniform(rng, 0.0025, 0.02);
  p.rj = p.ri * log_uniform(rng, 0.5, 2);
  p.normal = random_unit(rng);
  p.model = build_model({Vec3::Zero(), (p.ri + p.rj) * p.normal}, {p.ri, p.rj}, p.material, 1e-6);
  return p;
}

// Step sizes of a walk, scaled to the bond's own elastic limits so that a walk of a few dozen
// steps visits the elastic range, softening, unloading and both breaks. `drive` biases the
// extension towards tension (> 0) or compression (< 0).
struct WalkScales {
  Real extension, slip, bend, twist, tilt, spin, drive;
};
// Steps are capped at 2 % of the smaller radius: at the corners of the ranges (sigma_n^b =
// 100 MPa with E = 0.05 GPa) the elastic limit u0 = 2 R sigma_n^b / E is several radii, and a walk
// that scattered the particles metres apart would test the contact search's memory instead of the
// laws (see docs/stability.md, CellGrid).
WalkScales walk_scales(Rng& rng, const BondParams& p, Real r_min) {
  WalkScales w;
  const Real u_shear = p.shear_strength * p.area / p.ks;           // slip to the shear limit
  const Real th_bend = p.u0 / (p.bend_to_extension * p.kb);        // rotation to u0
  const Real th_twist = p.shear_strength / (p.edge_twist * p.kt);  // twist to the limit
  w.extension = 0.25 * p.u_max * log_uniform(rng, 0.1, 1);
  w.slip = 0.3 * u_shear * log_uniform(rng, 0.03, 1);
  w.bend = 0.2 * th_bend * log_uniform(rng, 0.01, 1);
  w.twist = 0.2 * th_twist * log_uniform(rng, 0.01, 1);
  w.extension = std::min(w.extension, 0.02 * r_min);
  w.slip = std::min(w.slip, 0.02 * r_min);
  w.tilt = log_uniform(rng, 1e-6, 0.05);  // rotation of the normal per step [rad]
  w.spin = log_uniform(rng, 1e-6, 0.05);
  w.drive = rng.symmetric();
  return w;
}

// The next step of a random walk of the pair's relative motion; `n` and `distance` carry the
// walk's geometry from step to step.
PairStep random_step(Rng& rng, const WalkScales& w, Vec3& n, Real& distance) {
  PairStep k;
  const Vec3 n_new = (n + random_vec(rng, w.tilt).cross(n)).normalized();
  k.tilt = n.cross(n_new);
  k.normal = n_new;
  n = n_new;
  distance += w.extension * (rng.symmetric() + 0.3 * w.drive);
  k.distance = distance;
  const Vec3 s = random_vec(rng, w.slip);
  k.slip = s - n * n.dot(s);
  const Vec3 b = random_vec(rng, w.bend);
  k.rotation = (b - n * n.dot(b)) + n * (w.twist * rng.symmetric());
  k.spin = w.spin * rng.symmetric();
  return k;
}

PairStep rotated(const Mat3& q, const PairStep& k) {
  PairStep r = k;
  r.normal = q * k.normal;
  r.slip = q * k.slip;
  r.rotation = q * k.rotation;
  r.tilt = q * k.tilt;
  return r;
}

BondState rotated(const Mat3& q, const BondState& s) {
  BondState r = s;
  r.shear = q * s.shear;
  r.bend = q * s.bend;
  r.normal = q * s.normal;
  return r;
}

struct LawCounts {
  int walks = 0, steps = 0, softened = 0, tension = 0, shear = 0, survived = 0, contact_steps = 0,
      contact_sliding = 0;
};

// One step of a broken bond's contact (docs/model.md 2.3): compression only, Coulomb-capped
// shear, objective under a rotation q of the whole walk. True when it holds.
bool contact_step_holds(const RandomPair& pair, const PairStep& k, const Mat3& q, Real f_scale,
                        Vec3& contact_shear, Vec3& contact_shear_q, LawCounts& count,
                        const std::string& where) {
  const BondParams& p = pair.model.bonds.at(0);
  PairLoad c, cq;
  const Real overlap = p.length0 - k.distance;
  frictional_contact(p.kn, p.ks, pair.material.mu, overlap, k, contact_shear, c);
  frictional_contact(p.kn, p.ks, pair.material.mu, overlap, rotated(q, k), contact_shear_q, cq);
  ++count.contact_steps;
  const Real fn = c.force.dot(k.normal);  // > 0 pushes j away from i
  const Real fs = (c.force - k.normal * fn).norm();
  if (overlap > 0 && fs >= pair.material.mu * fn * (1 - 1e-9) && fn > 0) ++count.contact_sliding;
  const bool ok =
      finite(c.force) && fn >= 0 && fs <= pair.material.mu * fn * (1 + 1e-9) + 1e-12 * fn &&
      (overlap > 0 || c.force.norm() == 0) && (cq.force - q * c.force).norm() <= 1e-9 * f_scale;
  EXPECT_TRUE(ok) << where << ": contact force " << c.force.transpose() << " fn " << fn << " fs "
                  << fs << " overlap " << overlap << " rotated defect "
                  << (cq.force - q * c.force).norm();
  return ok;
}

// An intact bond's loads inside its failure envelope: the Eq. 1 edge stress (tension positive)
// within the softening envelope, i.e. <= sigma_n^b, and the shear within Mohr-Coulomb (Eqs. 1,
// 3, 8): tau_max <= lambda sigma_s^b + mu_b sigma_c.
bool inside_failure_envelope(const BondParams& p, const BondState& s, const PairStep& k,
                             const PairLoad& load, const std::string& where) {
  const Vec3& nn = k.normal;
  const Real fn = -load.force.dot(nn);
  const Vec3 m_bend = load.moment - nn * nn.dot(load.moment);
  const Real edge = fn + p.area * p.edge_bend * m_bend.norm();  // sigma_max A [N]
  EXPECT_LE(edge, p.f_max * (1 + 1e-9))
      << where << ": edge stress x A " << edge << " > F_max " << p.f_max;
  const Vec3 fs = load.force - nn * nn.dot(load.force);
  const Real twist = nn.dot(load.moment);
  const Real sigma_c = fn < 0 ? -fn / p.area : 0;
  const Real tau_b = shear_reduction(p, s) * p.shear_strength + p.mu_b * sigma_c;
  const Real tau_max = fs.norm() / p.area + std::abs(twist) * p.edge_twist;
  EXPECT_LE(tau_max, tau_b * (1 + 1e-9))
      << where << ": tau_max " << tau_max << " > tau_b " << tau_b;
  return edge <= p.f_max * (1 + 1e-9) && tau_max <= tau_b * (1 + 1e-9);
}

// ---------------------------------------------------------------------------------------------
// The pure laws on random walks

TEST(Properties, BondLawInvariantsOnRandomWalks) {
  constexpr int kWalks = 4000, kSteps = 40;
  Rng rng(0x1ced0001);
  LawCounts count;
  int failures = 0;
  for (int walk = 0; walk < kWalks && failures < 10; ++walk) {
    const RandomPair pair = random_pair(rng);
    const BondParams& p = pair.model.bonds.at(0);
    const WalkScales w = walk_scales(rng, p, std::min(pair.ri, pair.rj));
    const Mat3 q = random_rotation(rng);
    BondState s, sq;
    s.normal = pair.normal;
    sq = rotated(q, s);
    Vec3 n = pair.normal;
    Real distance = p.length0;
    Vec3 contact_shear = Vec3::Zero(), contact_shear_q = Vec3::Zero();
    bool broken = false, softened = false;
    ++count.walks;
    for (int step = 0; step < kSteps && failures < 10; ++step) {
      const PairStep k = random_step(rng, w, n, distance);
      const std::string where = "walk " + std::to_string(walk) + " step " + std::to_string(step);
      const Real f_scale = p.f_max + p.kn * std::abs(distance - p.length0);
      if (broken) {
        failures +=
            !contact_step_holds(pair, k, q, f_scale, contact_shear, contact_shear_q, count, where);
        continue;
      }
      const BondState before = s;
      PairLoad load, load_q;
      const BondEvent e = parallel_bond(p, s, k, load);
      const BondEvent eq = parallel_bond(p, sq, rotated(q, k), load_q);
      ++count.steps;
      // Finite, monotone damage.
      const bool finite_state = finite(load.force) && finite(load.moment) && finite(s.shear) &&
                                finite(s.bend) && std::isfinite(s.twist) && std::isfinite(s.u_hist);
      EXPECT_TRUE(finite_state) << where;
      EXPECT_GE(s.u_hist, before.u_hist) << where;
      EXPECT_LE(s.secant, before.secant) << where;
      EXPECT_GE(s.secant, 0) << where;
      EXPECT_LE(s.secant, 1) << where;
      // Objectivity: the rotated walk gives the rotated loads and history, and the same event.
      EXPECT_EQ(e, eq) << where;
      const Real m_scale = f_scale * 2 * std::max(pair.ri, pair.rj);
      const Real defect_f = (load_q.force - q * load.force).norm();
      const Real defect_m = (load_q.moment - q * load.moment).norm();
      const Real defect_s = (sq.shear - q * s.shear).norm() + std::abs(sq.u_hist - s.u_hist) * p.kn;
      EXPECT_LE(defect_f, 1e-9 * f_scale) << where;
      EXPECT_LE(defect_m, 1e-9 * m_scale) << where;
      EXPECT_LE(defect_s, 1e-9 * f_scale) << where;
      if (s.u_hist > p.u0) softened = true;
      if (e != BondEvent::None) {
        // A broken bond carries nothing: parallel_bond leaves the load untouched (zero).
        EXPECT_EQ(load.force.norm() + load.moment.norm(), 0) << where;
        if (e == BondEvent::BrokeTension) {
          ++count.tension;
          EXPECT_GE(s.u_hist, p.u_max) << where << ": tension break before u_max";
        } else {
          ++count.shear;
        }
        broken = true;
        failures += !finite_state;
        continue;
      }
      const bool inside = inside_failure_envelope(p, s, k, load, where);
      failures += !finite_state || !inside || e != eq || defect_f > 1e-9 * f_scale;
    }
    if (softened) ++count.softened;
    if (!broken) ++count.survived;
  }
  std::printf(
      "[measure] bond law: %d walks, %d bond steps, %d contact steps (%d sliding); walks: %d "
      "softened, %d broke in tension, %d in shear, %d survived\n",
      count.walks, count.steps, count.contact_steps, count.contact_sliding, count.softened,
      count.tension, count.shear, count.survived);
  // The walks must reach every regime, or the properties above were never tested there.
  EXPECT_GT(count.tension, kWalks / 20);
  EXPECT_GT(count.shear, kWalks / 20);
  EXPECT_GT(count.survived, kWalks / 20);
  EXPECT_GT(count.softened, kWalks / 10);
  EXPECT_GT(count.contact_sliding, 100);
}

TEST(Properties, ContactLawNeverPullsAndStaysWithinCoulomb) {
  constexpr int kCases = 20000;
  Rng rng(0x1ced0002);
  int touching = 0, sliding = 0, failures = 0;
  for (int c = 0; c < kCases && failures < 10; ++c) {
    const Real kn = log_uniform(rng, 1e3, 1e9), ks = kn * log_uniform(rng, 0.01, 1);
    const Real mu = rng.uniform() < 0.1 ? 0 : rng.uniform();
    const Real scale = log_uniform(rng, 1e-9, 1e-4);  // overlaps and slips [m]
    const Vec3 n = random_unit(rng);
    // A history from earlier steps, possibly above the present limit (the overlap shrank).
    const Vec3 h0 = random_vec(rng, kn * scale * mu * 2);
    Vec3 h = h0 - n * n.dot(h0);
    PairStep k;
    k.normal = n;
    k.distance = 0.02;
    k.slip = random_vec(rng, scale);
    k.slip -= n * n.dot(k.slip);
    k.tilt = random_vec(rng, 0.01);
    k.spin = 0.01 * rng.symmetric();
    k.rotation.setZero();
    const Real overlap = scale * rng.symmetric();
    PairLoad load;
    frictional_contact(kn, ks, mu, overlap, k, h, load);
    const Real fn = load.force.dot(n);
    const Real fs = (load.force - n * fn).norm();
    const std::string where = "case " + std::to_string(c);
    bool ok = finite(load.force) && load.moment.norm() == 0;
    if (overlap <= 0) {
      ok = ok && load.force.norm() == 0 && h.norm() == 0;  // apart: no force, no memory
    } else {
      ++touching;
      if (fs >= mu * fn * (1 - 1e-12)) ++sliding;
      // fs is recomputed from the total force: its rounding is ~1e-16 fn.
      ok = ok && fn >= 0 && std::abs(fn - kn * overlap) <= 1e-12 * kn * overlap &&
           fs <= mu * fn * (1 + 1e-12) + 1e-12 * fn;
    }
    EXPECT_TRUE(ok) << where << ": overlap " << overlap << " fn " << fn << " fs " << fs << " mu "
                    << mu;
    failures += !ok;
  }
  std::printf("[measure] contact law: %d cases, %d touching, %d at the Coulomb limit\n", kCases,
              touching, sliding);
  EXPECT_GT(sliding, kCases / 10);
}

// ---------------------------------------------------------------------------------------------
// Through Simulation::step(): two particles driven by random velocities and spins

// Imposes random velocities and spins (the leapfrog's half-step variables) before each step,
// scaled so that the pair's relative motion per step is a fraction of the bond's elastic range.
void drive(Rng& rng, Simulation& sim, const WalkScales& w, Real dt) {
  State& s = sim.state();
  for (Index p = 0; p < 2; ++p) {
    s.v[p] = random_vec(rng, 0.5 * (w.extension + w.slip) / dt) +
             (p == 1 ? 0.3 * w.drive * w.extension / dt : 0.0) * s.bonds[0].normal;
    s.w[p] = random_vec(rng, 0.5 * (w.bend + w.twist) / dt);
  }
}

TEST(Properties, PairLoadsAreEqualAndOppositeAndObjective) {
  constexpr int kWalks = 1500, kSteps = 40;
  Rng rng(0x1ced0003);
  int failures = 0, broke = 0, contact_steps = 0;
  Real worst_balance = 0, worst_objectivity = 0;
  for (int walk = 0; walk < kWalks && failures < 10; ++walk) {
    const RandomPair pair = random_pair(rng);
    const BondParams& p = pair.model.bonds.at(0);
    const WalkScales w = walk_scales(rng, p, std::min(pair.ri, pair.rj));
    // The twin: the same pair rotated by q and translated by c.
    const Mat3 q = random_rotation(rng);
    const Vec3 c = random_vec(rng, 0.5);
    const std::vector<Vec3> x{Vec3::Zero(), (pair.ri + pair.rj) * pair.normal};
    const std::vector<Vec3> xq{c, c + q * x[1]};
    const Real m_min = std::min(pair.model.particles.mass[0], pair.model.particles.mass[1]);
    const Real dt = 0.1 * std::sqrt(m_min / std::max(p.kn, p.ks));
    StepSettings st;
    st.dt = dt;
    st.damping = Damping::None;
    Model mq = build_model(xq, {pair.ri, pair.rj}, pair.material, 1e-6);
    ASSERT_EQ(mq.bonds.size(), 1u);
    Simulation sim(pair.model, x, st), twin(std::move(mq), xq, st);
    for (int step = 0; step < kSteps && failures < 10; ++step) {
      drive(rng, sim, w, dt);
      for (Index k = 0; k < 2; ++k) {
        twin.state().v[k] = q * sim.state().v[k];
        twin.state().w[k] = q * sim.state().w[k];
      }
      const std::vector<Vec3> x0 = sim.state().x, xq0 = twin.state().x;
      sim.step();
      twin.step();
      const State& s = sim.state();
      const State& t = twin.state();
      const std::string where = "walk " + std::to_string(walk) + " step " + std::to_string(step);
      const Real f_scale = p.f_max + p.kn * std::abs((x0[1] - x0[0]).norm() - p.length0) + 1e-300;
      const Real m_scale = f_scale * 2 * std::max(pair.ri, pair.rj);
      // Equal and opposite, and no net moment about the origin (forces at their lever arms).
      const Real df = (s.f[0] + s.f[1]).norm() / f_scale;
      const Real dm =
          (s.t[0] + s.t[1] + x0[0].cross(s.f[0]) + x0[1].cross(s.f[1])).norm() / m_scale;
      // Objective: the rotated, translated twin feels the rotated loads.
      Real dq = 0;
      for (Index k = 0; k < 2; ++k)
        dq = std::max(
            {dq, (t.f[k] - q * s.f[k]).norm() / f_scale, (t.t[k] - q * s.t[k]).norm() / m_scale});
      worst_balance = std::max({worst_balance, df, dm});
      worst_objectivity = std::max(worst_objectivity, dq);
      bool ok = finite(s.f[0]) && finite(s.f[1]) && finite(s.t[0]) && finite(s.t[1]) &&
                df <= 1e-12 && dm <= 1e-12 && dq <= 1e-6 && s.bonds[0].broken == t.bonds[0].broken;
      if (s.bonds[0].broken) {
        // What is left is a contact: it pushes j away from i or does nothing, never pulls.
        ++contact_steps;
        const Vec3 n = (x0[1] - x0[0]).normalized();
        const Real fn = s.f[1].dot(n);
        const Real fs = (s.f[1] - n * fn).norm();
        ok = ok && fn >= -1e-12 * f_scale &&
             fs <= pair.material.mu * std::max(fn, 0.0) * (1 + 1e-9) + 1e-12 * f_scale;
        EXPECT_GE(fn, -1e-12 * f_scale) << where << ": a broken bond pulls";
      }
      EXPECT_TRUE(ok) << where << ": balance " << df << " " << dm << ", objectivity " << dq
                      << ", broken " << s.bonds[0].broken << "/" << t.bonds[0].broken;
      failures += !ok;
    }
    broke += sim.state().bonds[0].broken;
  }
  std::printf(
      "[measure] pair loads: %d walks (%d broke, %d contact steps): worst balance defect %.2e, "
      "worst objectivity defect %.2e (rotated and translated by up to 0.87 m)\n",
      kWalks, broke, contact_steps, worst_balance, worst_objectivity);
  EXPECT_GT(broke, kWalks / 10);
  EXPECT_GT(contact_steps, 1000);
}

TEST(Properties, ToolContactsNeverPullAndStayWithinCoulomb) {
  constexpr int kCases = 3000;
  Rng rng(0x1ced0004);
  int touching = 0, sliding = 0, failures = 0;
  for (int c = 0; c < kCases && failures < 10; ++c) {
    const Material mat = random_material(rng);
    const Real r = log_uniform(rng, 0.0025, 0.02);
    Model m = build_model({Vec3::Zero()}, {r}, mat, 1e-6);
    const Vec3 axis_or_normal = random_unit(rng);
    const Real kn = m.particles.kn_wall[0];
    const Real mass = m.particles.mass[0];
    const Real dt = 0.2 * std::sqrt(mass / kn);
    // Overlaps of up to 1e-3 R either side of touching, a moving tool.
    const Real gap = 1e-3 * r * rng.symmetric();
    const Vec3 tool_v = random_vec(rng, log_uniform(rng, 1e-4, 10));
    const bool cylinder = rng.uniform() < 0.5;
    const bool roller = rng.uniform() < 0.25;  // a frictionless tool: Coulomb with mu = 0
    if (cylinder) {
      const Real rc = log_uniform(rng, 0.002, 0.05);
      const Vec3 off = axis_or_normal.unitOrthogonal();
      m.tools.push_back(Cylinder{-(rc + r + gap) * off, axis_or_normal, rc, tool_v, roller});
    } else {
      m.tools.push_back(Plane{-(r + gap) * axis_or_normal, axis_or_normal, tool_v, roller});
    }
    StepSettings st;
    st.dt = dt;
    st.damping = Damping::None;
    Simulation sim(std::move(m), {Vec3::Zero()}, st);
    const Real mu = roller ? 0 : mat.mu_wall;
    for (int step = 0; step < 5; ++step) {
      State& s = sim.state();
      s.v[0] = random_vec(rng, 1e-3 * r / dt);
      s.w[0] = random_vec(rng, 1e-3 / dt);
      const Vec3 x0 = s.x[0];
      const Vec3 origin =
          std::visit([](const auto& tl) { return tl.point; }, sim.model().tools[0]) +
          s.tool_offset[0];
      Vec3 n =
          cylinder
              ? Vec3(x0 - origin - axis_or_normal * axis_or_normal.dot(x0 - origin)).normalized()
              : axis_or_normal;
      sim.step();
      const Vec3 f = sim.state().f[0];
      const Real fn = f.dot(n), fs = (f - n * fn).norm();
      const Real f_scale = kn * r * 1e-3;
      const std::string where = "case " + std::to_string(c) + " step " + std::to_string(step);
      // 1e-12 fn: the rounding of the normal, all that is left of fs on a frictionless tool.
      bool ok = finite(f) && fn >= 0 && fs <= mu * fn * (1 + 1e-9) + 1e-12 * fn + 1e-15 * f_scale &&
                (sim.state().tool_force[0] + f).norm() <= 1e-12 * f_scale;
      if (fn > 0) ++touching;
      if (fn > 0 && fs >= mu * fn * (1 - 1e-9)) ++sliding;
      EXPECT_TRUE(ok) << where << ": fn " << fn << " fs " << fs << " mu " << mu
                      << (cylinder ? " cylinder" : " plane");
      failures += !ok;
    }
  }
  std::printf("[measure] tool contacts: %d cases x 5 steps, %d touching, %d at the Coulomb limit\n",
              kCases, touching, sliding);
  EXPECT_GT(touching, kCases);
  EXPECT_GT(sliding, kCases / 10);
}

}  // namespace
