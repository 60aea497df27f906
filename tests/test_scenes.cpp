// The paper's two scenes (SPEC 5.1, 5.2): geometry, the stress formulas Eq. 10 and 11 on
// synthetic loads, and small end-to-end runs that peak, stop by the stop rule and repeat.
#include <gtest/gtest.h>

#include <cmath>

#include "dem/scenes/scene.h"
#include "dem/simulate.h"

namespace {

using dem::Real;

TEST(Scenes, CompressionIsThePapers5x5x15Lattice) {
  const dem::CompressionScene c;
  const dem::SceneSetup s = dem::setup_compression(c);
  EXPECT_EQ(s.counts[0], 5);
  EXPECT_EQ(s.counts[1], 5);
  EXPECT_EQ(s.counts[2], 15);
  EXPECT_EQ(s.x.size(), 375u);  // the paper's 375 particles
  ASSERT_EQ(s.tools.size(), 2u);
  // Plates touch the end layers: no gap, no overlap.
  Real zmin = 1e9, zmax = -1e9;
  for (const dem::Vec3& p : s.x) {
    zmin = std::min(zmin, p.z());
    zmax = std::max(zmax, p.z());
  }
  EXPECT_DOUBLE_EQ(std::get<dem::Plane>(s.tools[0]).point.z(), zmin - c.diameter / 2);
  EXPECT_DOUBLE_EQ(std::get<dem::Plane>(s.tools[1]).point.z(), zmax + c.diameter / 2);
  // H1 = 14 layers of sqrt(2/3) D = 228.6 mm (SPEC 5.1).
  EXPECT_NEAR(s.gauge_length, 14 * std::sqrt(2.0 / 3) * c.diameter, 1e-12);
}

TEST(Scenes, Eq10StressIsLoadOverNominalSection) {
  const dem::CompressionScene c;
  const dem::SceneSetup s = dem::setup_compression(c);
  const Real P = 18000;  // N
  EXPECT_NEAR(P * s.stress_per_force, P / (0.100 * 0.075), 1e-9);  // 2.4 MPa
  EXPECT_NEAR(1e-3 * s.gauge_length * s.strain_per_displacement, 1e-3, 1e-15);
}

TEST(Scenes, BendingBeamSpanAndEq11) {
  dem::BendingScene b;
  const dem::SceneSetup s = dem::setup_bending(b);
  // 5 layers across the 52 mm width, 5 rows over the 60 mm height, 31 spheres along 500 mm.
  EXPECT_EQ(s.x.size(), 31u * 5 * 5);
  ASSERT_EQ(s.tools.size(), 3u);
  const auto& left = std::get<dem::Cylinder>(s.tools[0]);
  const auto& right = std::get<dem::Cylinder>(s.tools[1]);
  const auto& nose = std::get<dem::Cylinder>(s.tools[2]);
  EXPECT_NEAR(right.point.x() - left.point.x(), b.span, 1e-12);
  EXPECT_NEAR(nose.point.x(), 0.5 * (left.point.x() + right.point.x()), 1e-12);
  EXPECT_GT(nose.point.z(), left.point.z());
  // Eq. 11 with the nominal section: sigma_f = 3/2 P S / (b1 h1^2).
  b.section = dem::BendingSection::Nominal;
  const dem::SceneSetup n = dem::setup_bending(b);
  const Real P = 1000;
  EXPECT_NEAR(P * n.stress_per_force, 1.5 * P * 0.400 / (0.052 * 0.060 * 0.060), 1e-6);
  // Tributary: 5 layers x sqrt(2/3) D by 5 rows x sqrt(3)/2 D.
  b.section = dem::BendingSection::Tributary;
  const dem::SceneSetup t = dem::setup_bending(b);
  const Real bw = 5 * std::sqrt(2.0 / 3) * b.diameter, h = 5 * std::sqrt(3.0) / 2 * b.diameter;
  EXPECT_NEAR(P * t.stress_per_force, 1.5 * P * 0.400 / (bw * h * h), 1e-6);
}

TEST(Scenes, ToolsTouchAJitteredSampleWithoutOverlap) {
  const dem::Imperfection imp{0.005, 7};
  const dem::CompressionScene c;
  const dem::SceneSetup s = dem::setup_compression(c, imp);
  const auto& bottom = std::get<dem::Plane>(s.tools[0]);
  const auto& top = std::get<dem::Plane>(s.tools[1]);
  Real gap_bottom = 1e9, gap_top = 1e9;
  for (size_t i = 0; i < s.x.size(); ++i) {
    gap_bottom = std::min(gap_bottom, (s.x[i] - bottom.point).dot(bottom.normal) - s.radius[i]);
    gap_top = std::min(gap_top, (s.x[i] - top.point).dot(top.normal) - s.radius[i]);
  }
  EXPECT_NEAR(gap_bottom, 0, 1e-15);
  EXPECT_NEAR(gap_top, 0, 1e-15);
  const dem::BendingScene b;
  const dem::SceneSetup bs = dem::setup_bending(b, imp);
  for (const dem::Tool& tool : bs.tools) {
    const auto& cyl = std::get<dem::Cylinder>(tool);
    Real gap = 1e9;
    for (size_t i = 0; i < bs.x.size(); ++i) {
      dem::Vec3 d = bs.x[i] - cyl.point;
      d -= d.dot(cyl.axis) * cyl.axis;
      gap = std::min(gap, d.norm() - cyl.radius - bs.radius[i]);
    }
    EXPECT_NEAR(gap, 0, 1e-12);
  }
}

// Small fast twins of the paper's scenes (32 and 48 spheres).
dem::CompressionScene small_compression() {
  dem::CompressionScene c;
  c.diameter = 0.040;
  return c;
}
dem::BendingScene small_beam() {
  dem::BendingScene b;
  b.diameter = 0.030;
  b.length = 0.250;
  b.span = 0.200;
  return b;
}

TEST(Scenes, SmallRunsPeakStopByTheStopRuleAndRepeat) {
  const dem::Material m;
  const dem::RunOptions o;
  for (const dem::Scene& scene : {dem::Scene{small_compression()}, dem::Scene{small_beam()}}) {
    const dem::Result a = dem::simulate(scene, m, o);
    ASSERT_EQ(a.status, dem::Status::Ok) << a.message;
    EXPECT_GT(a.peak_stress, 0.1e6);
    EXPECT_LT(a.peak_stress, 20e6);
    // Ok means the stop rule fired (load below stop_fraction of the peak after a break), well
    // before the 2 % displacement limit.
    ASSERT_FALSE(a.curve.displacement.empty());
    const Real limit = 0.02 * (a.scene == "compression" ? 4 * std::sqrt(2.0 / 3) * 0.040 : 0.200);
    EXPECT_LT(a.curve.displacement.back(), limit);
    EXPECT_GT(a.broken_tension + a.broken_shear, 0);
    const dem::Result b = dem::simulate(scene, m, o);
    EXPECT_EQ(a.peak_stress, b.peak_stress);  // bit for bit
    EXPECT_EQ(a.steps, b.steps);
    EXPECT_EQ(a.breaks.size(), b.breaks.size());
  }
}

TEST(Scenes, FailureModesShearInCompressionTensionInBending) {
  // The paper's Figs. 5-6: compression fails mostly in shear; bending breaks a far larger share
  // in tension. (With Eq. 8's shear stiffness lambda Ks a bond softened in tension keeps its
  // shear load and may finish in shear: at Table 1 the beam breaks 26 bonds in tension and 37
  // in shear up to the stop, against 114 and 969 in compression.)
  const dem::Material m;
  const dem::RunOptions o;
  const dem::Result c = dem::simulate(dem::CompressionScene{}, m, o);
  ASSERT_EQ(c.status, dem::Status::Ok) << c.message;
  EXPECT_GT(c.broken_shear, c.broken_tension);
  const dem::Result b = dem::simulate(dem::BendingScene{}, m, o);
  ASSERT_EQ(b.status, dem::Status::Ok) << b.message;
  const auto tension_share = [](const dem::Result& r) {
    return static_cast<double>(r.broken_tension) / (r.broken_tension + r.broken_shear);
  };
  EXPECT_GT(tension_share(b), 3 * tension_share(c));
  // Table 1 to the printed digit (docs/reproduction.md): an optimisation of the kernel that
  // changes any rounding shows here first (docs/performance.md keeps them bit-identical).
  EXPECT_EQ(c.steps, 6401);
  EXPECT_NEAR(c.peak_stress / 1e6, 2.478054928, 5e-10);
  EXPECT_EQ(b.steps, 6659);
  EXPECT_NEAR(b.peak_stress / 1e6, 1.276848724, 5e-10);
}

}  // namespace
