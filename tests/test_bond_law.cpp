// Closed-form checks of the pure interaction laws (dem/bond_law.h, dem/contact_law.h), called
// directly with constructed PairSteps: the elastic parallel bond (docs/model.md 2), tensile
// softening (Eqs. 5-7), the damage-reduced Mohr-Coulomb shear strength (Eqs. 3, 4, 8) and the
// frictional contact after breakage (docs/model.md 2.3). Sign conventions: loads are those on j,
// the normal points i -> j, the bond's normal force is tension-positive.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "dem/model.h"
#include "dem/random.h"
#include "tests/scalar_law.h"

namespace {

using namespace dem;

constexpr Real kD = 0.020, kR = kD / 2;

// Two touching D = 20 mm spheres along x with the Table 1 material (or a variant).
BondParams pair_bond(const Material& mat = Material{}) {
  const Model m = build_model({Vec3(0, 0, 0), Vec3(kD, 0, 0)}, {kR, kR}, mat, 1e-6);
  EXPECT_EQ(m.bonds.size(), 1u);
  return m.bonds.at(0);
}

// A step that moves nothing but the centre distance.
PairStep at_distance(const Vec3& n, Real distance) {
  PairStep k;
  k.normal = n;
  k.distance = distance;
  k.slip.setZero();
  k.rotation.setZero();
  k.tilt.setZero();
  k.spin = 0;
  return k;
}

Real rel_err(Real actual, Real expected) {
  return std::abs(actual - expected) / std::abs(expected);
}

// Tensile force (tension > 0) of the bond along its normal.
Real tension(const PairLoad& load, const Vec3& n) {
  return -load.force.dot(n);
}

// The monotone envelope of Fig. 2a: elastic to F_max at u0, then linear softening to u_max.
Real envelope(const BondParams& p, Real u) {
  if (u <= p.u0) return p.kn * u;
  if (u >= p.u_max) return 0;
  return p.f_max - p.kns * (u - p.u0);
}

// ---------------------------------------------------------------------------------------------
// Elastic parallel bond

TEST(BondLaw, ElasticComponentsMatchStiffnesses) {
  const BondParams p = pair_bond();
  // An oblique bond normal and an orthonormal in-plane basis.
  const Vec3 n = Vec3(1, 2, -0.5).normalized();
  const Vec3 t1 = n.unitOrthogonal();
  const Vec3 t2 = n.cross(t1);
  BondState s;
  s.normal = n;
  const Real e = 2e-6;                          // extension [m] (u0 = 14.8 um)
  const Vec3 slip = 1.5e-7 * t1 - 0.7e-7 * t2;  // tangential slip of j [m]
  const Vec3 rot_bend = 2e-5 * t2 + 1e-5 * t1;  // relative bending rotation [rad]
  const Real rot_twist = 3e-5;                  // relative twist [rad]
  PairStep k = at_distance(n, p.length0 + e);
  k.slip = slip;
  k.rotation = rot_bend + rot_twist * n;
  PairLoad load;
  ASSERT_EQ(parallel_bond(p, s, k, load), BondEvent::None);

  const Vec3 f_shear = load.force - n * n.dot(load.force);
  const Vec3 m_bend = load.moment - n * n.dot(load.moment);
  EXPECT_LT(rel_err(tension(load, n), p.kn * e), 1e-9);                    // Fn = Kn u
  EXPECT_LT((f_shear + p.ks * slip).norm() / (p.ks * slip.norm()), 1e-9);  // Fs = -Ks slip
  EXPECT_LT((m_bend + p.kb * rot_bend).norm() / (p.kb * rot_bend.norm()), 1e-9);
  EXPECT_LT(rel_err(-n.dot(load.moment), p.kt * rot_twist), 1e-9);  // Mt = -kt theta_t
  // The stored history is the undamaged elastic load.
  EXPECT_LT((s.shear - f_shear).norm(), 1e-12 * f_shear.norm());
  EXPECT_EQ(s.secant, 1);
  // Damage is driven by u_eq = u + |M| Rb A / (I Kn), the edge stress of Eq. 1 (here elastic).
  const Real inertia = kPi * std::pow(kR, 4) / 4;
  EXPECT_LT(rel_err(s.u_hist, e + m_bend.norm() * kR * p.area / (inertia * p.kn)), 1e-9);
  EXPECT_LT(s.u_hist, p.u0);

  // Compression uses the same Kn (the bond resists both ways while intact).
  BondState c;
  c.normal = n;
  PairLoad lc;
  ASSERT_EQ(parallel_bond(p, c, at_distance(n, p.length0 - e), lc), BondEvent::None);
  EXPECT_LT(rel_err(tension(lc, n), -p.kn * e), 1e-9);
  EXPECT_LT((lc.force - n * n.dot(lc.force)).norm(), 1e-15);
}

TEST(BondLaw, IncrementsAccumulateLinearly) {
  const BondParams p = pair_bond();
  const Vec3 n = Vec3::UnitX();
  BondState s;
  s.normal = n;
  PairLoad load;
  const Vec3 ds(0, 1e-8, -2e-8);
  const Vec3 dth(3e-7, 1e-6, 4e-7);
  for (int step = 1; step <= 50; ++step) {
    PairStep k = at_distance(n, p.length0);
    k.slip = ds;
    k.rotation = dth;
    ASSERT_EQ(parallel_bond(p, s, k, load), BondEvent::None);
    const Vec3 fs_expected = -p.ks * step * ds;
    const Vec3 mb_expected = -p.kb * step * Vec3(0, dth.y(), dth.z());
    const Real mt_expected = -p.kt * step * dth.x();
    EXPECT_LT((load.force - fs_expected).norm(), 1e-9 * fs_expected.norm());
    EXPECT_LT((load.moment - mb_expected - mt_expected * n).norm(), 1e-9 * mb_expected.norm());
  }
  // Reversing the motion brings every history component back to zero.
  for (int step = 0; step < 50; ++step) {
    PairStep k = at_distance(n, p.length0);
    k.slip = -ds;
    k.rotation = -dth;
    ASSERT_EQ(parallel_bond(p, s, k, load), BondEvent::None);
  }
  EXPECT_LT(load.force.norm(), 1e-9 * p.ks * 50 * ds.norm());
  EXPECT_LT(load.moment.norm(), 1e-9 * p.kb * 50 * dth.norm());
}

TEST(BondLaw, CarryWithFrameKeepsMagnitudeAndPlane) {
  const Vec3 n0 = Vec3::UnitX();
  const Eigen::AngleAxisd rot(1e-3, Vec3(0, 0.6, 0.8));
  const Vec3 n1 = rot * n0;
  Vec3 v(0, 3, -4);
  const Real before = v.norm();
  carry_with_frame(v, n1, n0.cross(n1), 2e-3);
  // A first-order update without renormalisation would change |v| by O(theta^2) = 1e-6 here.
  EXPECT_NEAR(v.norm(), before, 1e-10 * before);
  EXPECT_NEAR(v.dot(n1), 0, 1e-14 * before);
  // The vector followed the frame: it agrees with the rigidly rotated vector to second order
  // (tilt by the rotation, then 2e-3 rad of spin about the normal).
  const Vec3 expected = Eigen::AngleAxisd(2e-3, n1) * (rot * Vec3(0, 3, -4));
  EXPECT_LT((v - expected).norm(), 1e-5 * before);
  Vec3 zero = Vec3::Zero();
  carry_with_frame(zero, n1, n0.cross(n1), 0.1);
  EXPECT_EQ(zero.norm(), 0);
}

TEST(BondLaw, BendingDamagesAtTheBeamTheoryEdgeStress) {
  // Pure bending: sigma_max = |M| Rb / I (Eq. 1) reaches sigma_n at theta = u0 / Rb.
  const BondParams p = pair_bond();
  const Real theta_crit = Material{}.sigma_n * kPi * std::pow(kR, 4) / 4 / (kR * p.kb);
  EXPECT_LT(rel_err(theta_crit, p.u0 / kR), 1e-12);
  for (Real f : {0.999, 1.001, 1.5}) {
    BondState s;
    s.normal = Vec3::UnitX();
    PairStep k = at_distance(Vec3::UnitX(), p.length0);
    k.rotation = Vec3(0, 0, f * theta_crit);
    PairLoad load;
    ASSERT_EQ(parallel_bond(p, s, k, load), BondEvent::None);
    if (f < 1) {
      EXPECT_EQ(s.secant, 1) << f;
    } else {
      EXPECT_LT(s.secant, 1) << f;
      EXPECT_LT(rel_err(s.secant, secant_factor(p, f * p.u0)), 1e-12) << f;
      // The damage scales the bending moment too.
      EXPECT_LT(rel_err(load.moment.norm(), s.secant * p.kb * f * theta_crit), 1e-9) << f;
    }
  }
  // Tension and bending add: u_eq = u + |M| Rb A / (I Kn).
  BondState s;
  s.normal = Vec3::UnitX();
  PairStep k = at_distance(Vec3::UnitX(), p.length0 + 0.5 * p.u0);
  k.rotation = Vec3(0, 0.6 * theta_crit, 0);
  PairLoad load;
  ASSERT_EQ(parallel_bond(p, s, k, load), BondEvent::None);
  EXPECT_LT(rel_err(s.u_hist, 1.1 * p.u0), 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Tensile softening (Eqs. 5-7)

TEST(BondLaw, SecantFactorAndShearReduction) {
  const BondParams p = pair_bond();
  EXPECT_EQ(secant_factor(p, 0.5 * p.u0), 1);
  EXPECT_EQ(secant_factor(p, p.u0), 1);
  EXPECT_EQ(secant_factor(p, p.u_max), 0);
  for (Real u : {1.2 * p.u0, 2 * p.u0, 2.9 * p.u0}) {
    // (1 - omega) Kn u is the softening line.
    EXPECT_LT(rel_err(secant_factor(p, u) * p.kn * u, envelope(p, u)), 1e-12);
    BondState s;
    s.u_hist = u;
    s.secant = secant_factor(p, u);
    // lambda = residual tensile strength / F_max (Eq. 8).
    EXPECT_LT(rel_err(shear_reduction(p, s), envelope(p, u) / p.f_max), 1e-12);
  }
  // Eqs. 6 and 7 as printed: omega = (psi - 1) / psi with
  // psi = Kn^2 u / ((Kns + Kn) F_max - Kns Kn u) on the softening branch, so 1 - omega = 1 / psi.
  for (Real u : {1.01 * p.u0, 1.5 * p.u0, 2.5 * p.u0, 2.99 * p.u0}) {
    const Real psi = p.kn * p.kn * u / ((p.kns + p.kn) * p.f_max - p.kns * p.kn * u);
    const Real omega = (psi - 1) / psi;
    EXPECT_LT(rel_err(secant_factor(p, u), 1 - omega), 1e-12) << u / p.u0;
  }
  // The midpoint of the softening branch carries F_max / 2.
  const Real u_mid = 0.5 * (p.u0 + p.u_max);
  EXPECT_LT(rel_err(secant_factor(p, u_mid), 0.5 * p.f_max / (p.kn * u_mid)), 1e-12);
  EXPECT_LT(rel_err(p.u_max, 3 * p.u0), 1e-12);  // Kns = Kn / 2
}

TEST(BondLaw, TensileSofteningPathUnloadReloadAndBreak) {
  const BondParams p = pair_bond();
  const Vec3 n = Vec3(0.3, -0.4, 0.866).normalized();
  BondState s;
  s.normal = n;
  // Path: 0 -> u_mid (softening), u_mid -> -u0/2 (unload into compression), back to u_mid
  // (reload), then on to the break. du = u_max / 3000.
  const Real du = p.u_max / 3000;
  const Real u_mid = 0.5 * (p.u0 + p.u_max);
  std::vector<Real> path;
  for (Real u = 0; u < u_mid; u += du) path.push_back(u);
  for (Real u = u_mid; u > -0.5 * p.u0; u -= du) path.push_back(u);
  for (Real u = -0.5 * p.u0; u < u_mid; u += du) path.push_back(u);
  for (Real u = u_mid; u < 1.01 * p.u_max; u += du) path.push_back(u);

  Real work = 0, u_prev = 0, f_prev = 0, secant_prev = 1, u_hist = 0;
  Real secant_mid = -1;
  bool broke = false;
  Real u_break = 0;
  for (size_t q = 0; q < path.size(); ++q) {
    const Real u = path[q];
    PairLoad load;
    const BondEvent e = parallel_bond(p, s, at_distance(n, p.length0 + u), load);
    if (e != BondEvent::None) {
      EXPECT_EQ(e, BondEvent::BrokeTension);
      // Reported at u_max: the first sample at or beyond it.
      EXPECT_GE(u, p.u_max * (1 - 1e-12));
      EXPECT_LT(u, p.u_max + 1.01 * du);
      work += 0.5 * (f_prev + 0) * (p.u_max - u_prev);  // the last sliver down to F = 0
      broke = true;
      u_break = u;
      break;
    }
    const Real f = tension(load, n);
    u_hist = std::max(u_hist, u);
    if (std::abs(u - u_mid) < 0.5 * du && secant_mid < 0) secant_mid = s.secant;
    // Damage never decreases (history maximum).
    EXPECT_LE(s.secant, secant_prev) << "u = " << u;
    secant_prev = s.secant;
    Real expected;
    if (u >= u_hist) {
      expected = envelope(p, u);  // on the monotone envelope
    } else if (u >= 0) {
      expected = s.secant * p.kn * u;  // damaged secant (1 - omega) Kn through the origin
      EXPECT_LT(rel_err(s.secant, secant_factor(p, u_hist)), 1e-12);
    } else {
      expected = p.kn * u;  // the crack closes: full Kn in compression
    }
    EXPECT_NEAR(f, expected, 1e-9 * p.f_max) << "u / u0 = " << u / p.u0;
    if (q > 0) work += 0.5 * (f + f_prev) * (u - u_prev);
    u_prev = u;
    f_prev = f;
  }
  ASSERT_TRUE(broke);
  // The unload/reload branch was the secant of the midpoint: (1 - omega) = (F_max/2) / (Kn u_mid).
  EXPECT_LT(rel_err(secant_mid, 0.5 * p.f_max / (p.kn * u_mid)), 2 * du / u_mid);
  // Fracture energy: the unload/reload loop encloses no area, so the work to break is the
  // triangle F_max u_max / 2.
  const Real g_f = 0.5 * p.f_max * p.u_max;
  const Real err = std::abs(work - g_f) / g_f;
  std::printf(
      "[measure] dissipated energy %.6e J vs F_max u_max / 2 = %.6e J: error %.3e"
      " (break at u / u_max = %.5f)\n",
      work, g_f, err, u_break / p.u_max);
  EXPECT_LT(err, 0.01);
}

// ---------------------------------------------------------------------------------------------
// Shear failure (Eqs. 3, 4, 8)

struct ShearBreak {
  Real slip_before;      // shear slip at the last intact step [m]
  Real slip_break;       // shear slip at the step where it broke [m]
  Real worst_stiffness;  // largest relative defect of |Fs| = lambda Ks slip while intact
  Real lambda;           // shear reduction factor at the time of the ramp
  BondEvent event;
};

// Optional tensile excursion to u_damage (0 = none), then a compressive preload of normal stress
// sigma_pre (< 0: tensile preload), then a shear-slip ramp of 4000 steps to slip_guess and on
// until the bond breaks.
ShearBreak shear_ramp(const BondParams& p, Real u_damage, Real sigma_pre, Real slip_guess) {
  const Vec3 n = Vec3::UnitZ();
  BondState s;
  s.normal = n;
  PairLoad load;
  for (int q = 1; q <= 100 && u_damage > 0; ++q)
    EXPECT_EQ(parallel_bond(p, s, at_distance(n, p.length0 + u_damage * q / 100), load),
              BondEvent::None);
  // The crack closes: the compressive normal force uses the undamaged Kn.
  const Real d = p.length0 - sigma_pre * p.area / (sigma_pre > 0 ? p.kn : s.secant * p.kn);
  EXPECT_EQ(parallel_bond(p, s, at_distance(n, d), load), BondEvent::None);
  EXPECT_LT(rel_err(-tension(load, n) / p.area, sigma_pre), 1e-9);
  ShearBreak out{};
  out.lambda = shear_reduction(p, s);
  const Vec3 dir = Vec3(1, 1, 0).normalized();
  const Real ds = slip_guess / 4000;
  for (int q = 1; q < 100000; ++q) {
    PairStep k = at_distance(n, d);
    k.slip = ds * dir;
    const BondEvent e = parallel_bond(p, s, k, load);
    if (e != BondEvent::None) {
      out.event = e;
      out.slip_break = q * ds;
      return out;
    }
    out.slip_before = q * ds;
    const Real fs = (load.force - n * n.dot(load.force)).norm();
    out.worst_stiffness = std::max(out.worst_stiffness, rel_err(fs, out.lambda * p.ks * q * ds));
  }
  ADD_FAILURE() << "no shear break";
  return out;
}

// Eq. 8 with Fig. 2b: a bond damaged to lambda has the shear stiffness lambda Ks and breaks at
// F_s = A (lambda sigma_s^b + mu_b sigma_c), i.e. at the slip A (lambda sigma_s^b + mu_b sigma_c)
// / (lambda Ks).
void check_shear_break(const Material& mat, Real u_damage_over_u0, Real sigma_pre) {
  const BondParams p = pair_bond(mat);
  // lambda predicted from the softening line (Eq. 8).
  const Real u_damage = u_damage_over_u0 * p.u0;
  const Real lambda = u_damage > p.u0 ? envelope(p, u_damage) / p.f_max : 1;
  const Real tau_b = lambda * mat.sigma_s + mat.mu_b * std::max(sigma_pre, 0.0);
  const Real slip_b = tau_b * p.area / (lambda * p.ks);
  const ShearBreak b = shear_ramp(p, u_damage, sigma_pre, slip_b);
  EXPECT_EQ(b.event, BondEvent::BrokeShear);
  EXPECT_LT(rel_err(b.lambda, lambda), 1e-9);
  EXPECT_LT(b.worst_stiffness, 1e-9);
  std::printf(
      "[measure] shear break mu_b %.2f lambda %.4f sigma_pre %.3g MPa: slip %.6g um vs %.6g um "
      "(closed form), stiffness defect %.1e\n",
      mat.mu_b, b.lambda, sigma_pre / 1e6, b.slip_break * 1e6, slip_b * 1e6, b.worst_stiffness);
  // Nothing breaks below the strength, and it breaks on the first step beyond it (4000 steps
  // to the closed-form slip).
  EXPECT_LE(b.slip_before, slip_b * (1 + 1e-12));
  EXPECT_GE(b.slip_break, slip_b * (1 - 1e-12));
  EXPECT_LT(b.slip_break - b.slip_before, slip_b / 3999);
}

TEST(BondLaw, ShearBreakUnderCompressionNoBondFriction) {
  Material mat;
  mat.mu_b = 0;
  check_shear_break(mat, 0, mat.sigma_n);
}

TEST(BondLaw, ShearBreakUnderCompressionWithBondFriction) {
  Material mat;
  mat.mu_b = 0.2;
  check_shear_break(mat, 0, mat.sigma_n);
  check_shear_break(mat, 0, 3 * mat.sigma_n);
}

TEST(BondLaw, ShearBreakOfDamagedBond) {
  for (Real mu_b : {0.0, 0.2}) {
    Material mat;
    mat.mu_b = mu_b;
    check_shear_break(mat, 1.8, mat.sigma_n);  // softening branch: lambda = 0.6
    check_shear_break(mat, 2.5, mat.sigma_n);  // lambda = 0.25
  }
}

TEST(BondLaw, ShearBreakInTensionIgnoresBondFriction) {
  // sigma_n of Eq. 3 is the compressive stress: 0 under tension.
  Material mat;
  mat.mu_b = 0.3;
  check_shear_break(mat, 0, -0.5 * mat.sigma_n);
}

TEST(BondLaw, TwistAloneBreaksInShear) {
  // tau_max = |Mt| Rb / J reaches lambda sigma_s at theta = sigma_s J / (Rb kt): the twisting
  // stiffness falls by lambda with the strength (Eq. 8), so the angle is that of an intact bond.
  const BondParams p = pair_bond();
  const Real polar = kPi * std::pow(kR, 4) / 2;
  const Real theta = Material{}.sigma_s * polar / (kR * p.kt);
  for (Real u_damage : {0.0, 1.8 * p.u0}) {
    const Real lambda = u_damage > p.u0 ? envelope(p, u_damage) / p.f_max : 1;
    for (Real f : {0.998, 1.002}) {
      BondState s;
      s.normal = Vec3::UnitX();
      s.u_hist = u_damage;
      s.secant = secant_factor(p, u_damage);
      PairStep k = at_distance(Vec3::UnitX(), p.length0);
      k.rotation = Vec3(f * theta, 0, 0);
      PairLoad load;
      EXPECT_EQ(parallel_bond(p, s, k, load), f < 1 ? BondEvent::None : BondEvent::BrokeShear) << f;
      if (f < 1) {
        EXPECT_LT(rel_err(-load.moment.x(), lambda * p.kt * f * theta), 1e-12) << u_damage;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Frictional contact after breakage (docs/model.md 2.3)

TEST(ContactLaw, CompressionOnlyNoCohesion) {
  const Real kn = 1.5e7, ks = 0.75e7, mu = 0.1;
  const Vec3 n = Vec3(0, 1, 1).normalized();
  Vec3 shear(0.5, 0, 0);  // a history from an earlier overlap
  PairLoad load;
  for (Real overlap : {-1e-6, 0.0}) {
    Vec3 h = shear;
    PairStep k = at_distance(n, kD);
    k.slip = Vec3(1e-7, 0, 0);
    frictional_contact(kn, ks, mu, overlap, k, h, load);
    EXPECT_EQ(load.force.norm(), 0) << overlap;
    EXPECT_EQ(load.moment.norm(), 0) << overlap;
    EXPECT_EQ(h.norm(), 0) << "history kept at overlap " << overlap;
  }
  // In overlap: pushes j away from i with Kn x overlap.
  Vec3 h = Vec3::Zero();
  frictional_contact(kn, ks, mu, 2e-6, at_distance(n, kD), h, load);
  EXPECT_LT((load.force - kn * 2e-6 * n).norm(), 1e-12 * kn * 2e-6);
}

TEST(ContactLaw, CoulombLimitWhileSliding) {
  const Real kn = 1.5e7, ks = 0.75e7, mu = 0.1, overlap = 1e-6;
  const Vec3 n = Vec3::UnitZ();
  const Real fn = kn * overlap;
  const Vec3 dir = Vec3(3, 4, 0).normalized();
  const Real ds = mu * fn / ks / 50;  // sticks for 50 steps, then slides
  Vec3 h = Vec3::Zero();
  PairLoad load;
  for (int q = 1; q <= 200; ++q) {
    PairStep k = at_distance(n, kD);
    k.slip = ds * dir;
    frictional_contact(kn, ks, mu, overlap, k, h, load);
    const Vec3 fs = load.force - n * n.dot(load.force);
    EXPECT_NEAR(n.dot(load.force), fn, 1e-12 * fn);
    EXPECT_LE(fs.norm(), mu * fn * (1 + 1e-12));
    const Real expected = std::min(ks * q * ds, mu * fn);
    EXPECT_NEAR(fs.norm(), expected, 1e-9 * mu * fn) << q;
    EXPECT_LT((fs.normalized() + dir).norm(), 1e-12);  // opposes the slip
  }
  // Reversal: the capped spring unloads elastically at once (no memory of the slid distance).
  PairStep k = at_distance(n, kD);
  k.slip = -ds * dir;
  frictional_contact(kn, ks, mu, overlap, k, h, load);
  EXPECT_NEAR(load.force.head<2>().norm(), mu * fn - ks * ds, 1e-9 * mu * fn);
  // The limit follows the normal force when the overlap shrinks.
  frictional_contact(kn, ks, mu, 0.5 * overlap, at_distance(n, kD), h, load);
  EXPECT_NEAR(load.force.head<2>().norm(), 0.5 * mu * fn, 1e-9 * mu * fn);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The bond law on lanes (two bonds per SSE2 register, the bond loop of dem/simulation.cpp) must
// give bit for bit what the scalar law gives, and the scalar law what the Eigen formulation it
// replaced gave (kept here as the reference), in every state: elastic, softening, breaking.

// The law written with Eigen vectors, an independent formulation of the same equations.
// Its frame rotation: the Cayley rotation by a = (tilt + spin n_mid) / 2 on Eigen vectors.
struct FrameRotation {
  Vec3 a;
  Real c;
};
FrameRotation frame_rotation(const Vec3& normal, const Vec3& tilt, Real spin) {
  const Vec3 a = 0.5 * (tilt + (normal - 0.5 * tilt.cross(normal)) * spin);
  return {a, 2 / (1 + a.squaredNorm())};
}
void carry_with_frame(Vec3& v, const Vec3& normal, const FrameRotation& r) {
  const Vec3 av = r.a.cross(v);
  v += r.c * (av + r.a.cross(av));
  v -= normal * normal.dot(v);
}

BondEvent eigen_reference_bond(const BondParams& p, BondState& s, const PairStep& k,
                               PairLoad& out) {
  const Vec3& n = k.normal;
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
  const Real extension = k.distance - p.length0;
  const Real u_eq = extension + p.bend_to_extension * bend.norm();
  if (u_eq > s.u_hist) {
    s.u_hist = u_eq;
    s.secant = secant_factor(p, u_eq);
    if (u_eq >= p.u_max) return BondEvent::BrokeTension;
  }
  const Real fn = extension > 0 ? s.secant * p.kn * extension : p.kn * extension;
  const Real lambda = s.u_hist <= p.u0 ? 1 : s.secant * p.kn * s.u_hist / p.f_max;
  const Vec3 shear = lambda * shear_el;
  const Real twist = lambda * s.twist;
  const Real sigma_c = fn < 0 ? -fn / p.area : 0;
  const Real tau_b = lambda * p.shear_strength + p.mu_b * sigma_c;
  const Real shear_room = p.area * (tau_b - std::abs(twist) * p.edge_twist);
  if (shear_room < 0 || shear.squaredNorm() > shear_room * shear_room) return BondEvent::BrokeShear;
  out.force = -fn * n + shear;
  out.moment = s.secant * bend + twist * n;
  return BondEvent::None;
}

bool same_bits(Real a, Real b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}
bool same_bits(const Vec3& a, const Vec3& b) {
  return same_bits(a.x(), b.x()) && same_bits(a.y(), b.y()) && same_bits(a.z(), b.z());
}
bool same_bits(const BondState& a, const BondState& b) {
  return same_bits(a.shear, b.shear) && same_bits(a.bend, b.bend) && same_bits(a.twist, b.twist) &&
         same_bits(a.u_hist, b.u_hist) && same_bits(a.secant, b.secant);
}

TEST(BondLaw, LanesAndScalarAndEigenAgreeBitForBit) {
  Rng rng(42);
  Material mat;
  mat.mu_b = 0.3;
  const BondParams p0 = pair_bond(mat);
  auto vec = [&](Real scale) -> Vec3 {
    return Vec3(rng.symmetric(), rng.symmetric(), rng.symmetric()) * scale;
  };
  int events[3] = {0, 0, 0};
  for (int trial = 0; trial < 4000; ++trial) {
    BondParams p[2];
    BondState s[2];
    PairStep k[2];
    for (int l = 0; l < 2; ++l) {
      p[l] = p0;
      p[l].shear_strength *= 0.5 + rng.uniform();
      // History: anywhere from undamaged to nearly broken; loads up to the strength.
      s[l].u_hist = rng.uniform() < 0.5 ? 0 : rng.uniform() * p0.u_max;
      s[l].secant = secant_factor(p0, s[l].u_hist);
      k[l].normal = vec(1).normalized();
      s[l].shear = vec(p0.f_max);
      s[l].shear -= k[l].normal * k[l].normal.dot(s[l].shear);
      s[l].bend = vec(p0.f_max * kR / 4);
      s[l].twist = rng.symmetric() * p0.f_max * kR / 4;
      k[l].distance = p0.length0 + rng.symmetric() * 1.5 * p0.u_max;
      k[l].slip = vec(0.3 * p0.u0);
      k[l].rotation = vec(0.3 * p0.u0 / kR);
      k[l].tilt = vec(1e-3);
      k[l].spin = rng.symmetric() * 1e-3;
    }
    BondHistory<Lanes> h{v3(s[0].shear, s[1].shear), v3(s[0].bend, s[1].bend),
                         Lanes{s[0].twist, s[1].twist}, Lanes{s[0].u_hist, s[1].u_hist},
                         Lanes{s[0].secant, s[1].secant}};
    const struct {
      Lanes length0, kn, ks, kb, kt, area, edge_twist, bend_to_extension, f_max, u0, u_max, kns,
          shear_strength, mu_b;
    } pl{{p[0].length0, p[1].length0},
         {p[0].kn, p[1].kn},
         {p[0].ks, p[1].ks},
         {p[0].kb, p[1].kb},
         {p[0].kt, p[1].kt},
         {p[0].area, p[1].area},
         {p[0].edge_twist, p[1].edge_twist},
         {p[0].bend_to_extension, p[1].bend_to_extension},
         {p[0].f_max, p[1].f_max},
         {p[0].u0, p[1].u0},
         {p[0].u_max, p[1].u_max},
         {p[0].kns, p[1].kns},
         {p[0].shear_strength, p[1].shear_strength},
         {p[0].mu_b, p[1].mu_b}};
    const PairStepT<Lanes> kl{v3(k[0].normal, k[1].normal), Lanes{k[0].distance, k[1].distance},
                              v3(k[0].slip, k[1].slip),     v3(k[0].rotation, k[1].rotation),
                              v3(k[0].tilt, k[1].tilt),     Lanes{k[0].spin, k[1].spin}};
    const BondStep<Lanes> r = bond_law(pl, h, kl);
    for (int l = 0; l < 2; ++l) {
      BondState scalar = s[l], reference = s[l];
      PairLoad ls, lr;
      const BondEvent es = parallel_bond(p[l], scalar, k[l], ls);
      const BondEvent er = eigen_reference_bond(p[l], reference, k[l], lr);
      ASSERT_EQ(es, er) << trial;
      ASSERT_TRUE(same_bits(scalar, reference)) << trial;
      ASSERT_TRUE(same_bits(ls.force, lr.force) && same_bits(ls.moment, lr.moment)) << trial;
      ++events[static_cast<int>(es)];
      BondState lanes = s[l];
      lanes.shear = lane(h.shear, l);
      lanes.bend = lane(h.bend, l);
      lanes.twist = h.twist[l];
      lanes.u_hist = h.u_hist[l];
      lanes.secant = h.secant[l];
      ASSERT_TRUE(same_bits(lanes, scalar)) << trial << " lane " << l;
      const BondEvent el = r.tension[l] ? BondEvent::BrokeTension
                           : r.shear[l] ? BondEvent::BrokeShear
                                        : BondEvent::None;
      ASSERT_EQ(el, es) << trial << " lane " << l;
      if (es == BondEvent::None) {
        ASSERT_TRUE(same_bits(lane(r.force, l), ls.force) &&
                    same_bits(lane(r.moment, l), ls.moment))
            << trial;
      }
    }
  }
  // Every path was taken (of 8,000 bond steps: about 5,000 intact, 2,800 tension, 130 shear
  // breaks).
  EXPECT_GT(events[0], 1000);
  EXPECT_GT(events[1], 1000);
  EXPECT_GT(events[2], 50);
}
