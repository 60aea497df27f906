// The paper's two scenes (docs/model.md 5.1, 5.2): geometry, the stress formulas Eq. 10 and 11 on
// synthetic loads, and small end-to-end runs that peak, stop by the stop rule and repeat.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <set>
#include <variant>
#include <vector>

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
  // H1 = 14 layers of sqrt(2/3) D = 228.6 mm (docs/model.md 5.1).
  EXPECT_NEAR(s.gauge_length, 14 * std::sqrt(2.0 / 3) * c.diameter, 1e-12);
}

// A random prism of 96 spheres (seed 3), D = 12 mm, 48 x 48 x 72 mm.
dem::CompressionScene small_random_prism() {
  dem::CompressionScene c;
  c.lattice = dem::Lattice::Random;
  c.diameter = 0.012;
  c.a1 = c.a2 = 0.048;
  c.height = 0.072;
  return c;
}

TEST(Scenes, RandomCompressionSampleIsSeatedAndAtRest) {
  // A random packing fills the nominal box, seated on both plates: each plate touches the
  // outermost sphere with zero gap and no sphere crosses it; bonded at rest, nothing moves.
  const dem::CompressionScene c = small_random_prism();
  const dem::SceneSetup s = dem::setup_compression(c, {0, 3});
  ASSERT_GT(s.x.size(), 50u);
  const Real bottom = std::get<dem::Plane>(s.tools[0]).point.z();
  const Real top = std::get<dem::Plane>(s.tools[1]).point.z();
  Real lowest = 1e9, highest = -1e9;
  for (size_t i = 0; i < s.x.size(); ++i) {
    lowest = std::min(lowest, s.x[i].z() - s.radius[i]);
    highest = std::max(highest, s.x[i].z() + s.radius[i]);
  }
  EXPECT_EQ(bottom, lowest);
  EXPECT_EQ(top, highest);
  EXPECT_NEAR(top - bottom, c.height, 2e-3 * c.diameter);  // packed against the box faces
  EXPECT_EQ(s.gauge_length, top - bottom);
  EXPECT_NEAR(s.section_width * s.section_height, c.a1 * c.a2, 1e-15);
  // The same seed gives the same sample; another seed another.
  EXPECT_EQ(dem::setup_compression(c, {0, 3}).x, s.x);
  EXPECT_NE(dem::setup_compression(c, {0, 4}).x[0], s.x[0]);
}

TEST(Scenes, TheFirstMoveIntoASeatedSampleIsNoDivergence) {
  // Checked at every step: the platens' first move into a random sample seated on them stores
  // 1/2 k (v dt)^2 in each touching sphere's spring before the next force books it as work,
  // which the energy balance allows for.
  const dem::CompressionScene c = small_random_prism();
  dem::RunOptions o;
  o.check_every = 1;
  o.max_steps = 50;
  const dem::Result r = dem::simulate(c, dem::Material{}, o);
  EXPECT_EQ(r.status, dem::Status::NoPeak) << r.message;
  EXPECT_EQ(r.steps, 50);
}

TEST(Scenes, RandomBeamIsTouchedByItsToolsAndDividesByItsBox) {
  // A random beam: the nose at the middle of the box, the supports at +- S/2 with S as asked
  // (no lattice to round to), every tool touching the packing with zero overlap; the tributary
  // section of a random packing is the box it fills.
  dem::BendingScene b;
  b.lattice = dem::Lattice::Random;
  b.diameter = 0.012;
  b.width = b.height = 0.048;
  b.length = 0.200;
  b.span = 0.150;
  const dem::SceneSetup s = dem::setup_bending(b, {0, 5});
  ASSERT_GT(s.x.size(), 50u);
  ASSERT_EQ(s.tools.size(), 3u);
  EXPECT_EQ(s.span, b.span);
  const auto& nose = std::get<dem::Cylinder>(s.tools[2]);
  EXPECT_DOUBLE_EQ(nose.point.x(), b.length / 2);
  EXPECT_NEAR(
      std::get<dem::Cylinder>(s.tools[1]).point.x() - std::get<dem::Cylinder>(s.tools[0]).point.x(),
      b.span, 1e-12);
  for (const dem::Tool& tool : s.tools) {
    const auto& c = std::get<dem::Cylinder>(tool);
    Real closest = 1e9;
    for (size_t i = 0; i < s.x.size(); ++i) {
      const dem::Vec3 d = s.x[i] - c.point;
      closest = std::min(closest, std::hypot(d.x(), d.z()) - c.radius - s.radius[i]);
    }
    EXPECT_NEAR(closest, 0, 1e-12);  // touching, no overlap
  }
  EXPECT_NEAR(s.section_width, b.width, 1e-15);
  EXPECT_NEAR(s.section_height, b.height, 1e-15);
  EXPECT_EQ(dem::setup_bending(b, {0, 5}).x, s.x);
}

// Share of a plane's area covered by the discs of the spheres that touch it (gap below 1e-3 D):
// a face rough at a fraction of D meets a tool one sphere at a time, a seated one everywhere.
Real seated_area(const dem::SceneSetup& s, const dem::Vec3& point, const dem::Vec3& normal,
                 Real area) {
  Real covered = 0;
  for (size_t i = 0; i < s.x.size(); ++i)
    if (normal.dot(s.x[i] - point) - s.radius[i] < 1e-3 * s.diameter)
      covered += M_PI * s.radius[i] * s.radius[i];
  return covered / area;
}

TEST(Scenes, RandomPackingsAreSeatedOnTheToolsPlanes) {
  // Packed against the platens (and the beam's top and bottom faces), the spheres of each face
  // touch its plane over more than half of it; a packing cut from a bulk one would touch at a
  // few spheres. The size ratio defaults to 1.5: monodisperse spheres order against a wall.
  dem::CompressionScene c;
  EXPECT_GE(c.size_ratio, 1.5);
  c.lattice = dem::Lattice::Random;
  c.diameter = 0.008;
  c.a1 = c.a2 = 0.048;
  c.height = 0.064;
  const dem::SceneSetup s = dem::setup_compression(c, {0, 2});
  for (const dem::Tool& tool : s.tools) {
    const auto& plane = std::get<dem::Plane>(tool);
    EXPECT_GT(seated_area(s, plane.point, plane.normal, c.a1 * c.a2), 0.5);
  }
  dem::BendingScene b;
  EXPECT_GE(b.size_ratio, 1.5);
  b.lattice = dem::Lattice::Random;
  b.diameter = 0.008;
  b.width = b.height = 0.040;
  b.length = 0.120;
  b.span = 0.100;
  const dem::SceneSetup beam = dem::setup_bending(b, {0, 2});
  EXPECT_GT(seated_area(beam, dem::Vec3::Zero(), dem::Vec3::UnitZ(), b.width * b.length), 0.5);
  EXPECT_GT(seated_area(beam, dem::Vec3(0, 0, b.height), -dem::Vec3::UnitZ(), b.width * b.length),
            0.5);
}

TEST(Scenes, TiltedPlatenTouchesTheSampleAtItsAngle) {
  // platen_tilt_deg turns the top platen about the y axis; it touches the sample with no overlap
  // anywhere and still moves along -z. A random packing is packed against the tilted plane, so
  // it is seated there too; a lattice's flat top meets it along one edge. Tilt 0 is flat.
  dem::CompressionScene c;
  c.lattice = dem::Lattice::Random;
  c.diameter = 0.008;
  c.a1 = c.a2 = 0.040;
  c.height = 0.064;
  const dem::SceneSetup flat = dem::setup_compression(c, {0, 2});
  c.platen_tilt_deg = 0.5;
  const dem::SceneSetup tilted = dem::setup_compression(c, {0, 2});
  const auto& top0 = std::get<dem::Plane>(flat.tools[1]);
  const auto& top = std::get<dem::Plane>(tilted.tools[1]);
  EXPECT_EQ(top0.normal, -dem::Vec3::UnitZ());
  EXPECT_NEAR(std::acos(-top.normal.z()) * 180 / M_PI, 0.5, 1e-9);
  EXPECT_NEAR(top.normal.norm(), 1, 1e-15);
  EXPECT_EQ(top.velocity, top0.velocity);
  Real closest = 1e9;
  for (size_t i = 0; i < tilted.x.size(); ++i)
    closest = std::min(closest, top.normal.dot(tilted.x[i] - top.point) - tilted.radius[i]);
  EXPECT_NEAR(closest, 0, 1e-12);
  EXPECT_GT(seated_area(tilted, top.point, top.normal, c.a1 * c.a2), 0.5);
  // The lattice: over its 40 mm face the tilt opens a gap of up to 40 tan(0.5 deg) = 0.35 mm.
  c.lattice = dem::Lattice::HCP;
  const dem::SceneSetup lattice = dem::setup_compression(c);
  const auto& lattice_top = std::get<dem::Plane>(lattice.tools[1]);
  EXPECT_LT(seated_area(lattice, lattice_top.point, lattice_top.normal, c.a1 * c.a2), 0.5);
}

TEST(Scenes, SpheresAcrossSetsTheDiameterOfBothTests) {
  // spheres_across = N: D is the shorter side of the section over N (h / D = N); 0 keeps D.
  dem::CompressionScene c;
  c.spheres_across = 15;
  c.resolve_diameter();
  EXPECT_DOUBLE_EQ(c.diameter, 0.075 / 15);
  dem::BendingScene b;
  b.spheres_across = 10;
  b.resolve_diameter();
  EXPECT_DOUBLE_EQ(b.diameter, 0.052 / 10);
  dem::BendingScene unchanged;
  unchanged.resolve_diameter();
  EXPECT_EQ(unchanged.diameter, dem::BendingScene{}.diameter);
}

TEST(Scenes, Eq10StressIsLoadOverNominalSection) {
  dem::CompressionScene c;
  c.section = dem::SectionRule::Nominal;
  const dem::SceneSetup s = dem::setup_compression(c);
  const Real P = 18000;                                            // N
  EXPECT_NEAR(P * s.stress_per_force, P / (0.100 * 0.075), 1e-9);  // 2.4 MPa
  EXPECT_NEAR(1e-3 * s.gauge_length * s.strain_per_displacement, 1e-3, 1e-15);
}

// The sides of each section rule, by hand. Compression at D = 20 mm: 5 spheres per row (D
// apart), 5 rows (sqrt(3)/2 D apart; odd rows and B layers shifted by D/2 along the row, B
// layers by D / (2 sqrt 3) across).
TEST(Scenes, CompressionSectionRules) {
  dem::CompressionScene c;
  const Real D = c.diameter, row = std::sqrt(3.0) / 2 * D;
  struct Expect {
    dem::SectionRule rule;
    Real a1, a2;
  };
  for (const Expect& e : {Expect{dem::SectionRule::Nominal, 0.100, 0.075},
                          Expect{dem::SectionRule::Envelope, 4 * D + D / 2 + D / 2 + D,
                                 4 * row + D / (2 * std::sqrt(3.0)) + D},
                          Expect{dem::SectionRule::Tributary, 5 * D, 5 * row}}) {
    c.section = e.rule;
    const dem::SceneSetup s = dem::setup_compression(c);
    EXPECT_EQ(s.section, e.rule);
    EXPECT_NEAR(s.section_width, e.a1, 1e-12) << dem::to_string(e.rule);
    EXPECT_NEAR(s.section_height, e.a2, 1e-12) << dem::to_string(e.rule);
    EXPECT_NEAR(s.stress_per_force, 1 / (e.a1 * e.a2), 1e-9) << dem::to_string(e.rule);
    EXPECT_NEAR(s.modulus_per_stiffness, s.gauge_length / (e.a1 * e.a2), 1e-9);
  }
}

// Bending at D = 16 mm, layers across the width: 5 layers (sqrt(2/3) D apart), 5 rows up the
// height (sqrt(3)/2 D apart, B layers shifted by D / (2 sqrt 3)).
TEST(Scenes, BendingSectionRules) {
  dem::BendingScene b;
  const Real D = b.diameter, layer = std::sqrt(2.0 / 3) * D, row = std::sqrt(3.0) / 2 * D;
  struct Expect {
    dem::SectionRule rule;
    Real b1, h1;
  };
  for (const Expect& e :
       {Expect{dem::SectionRule::Nominal, 0.052, 0.060},
        Expect{dem::SectionRule::Envelope, 4 * layer + D, 4 * row + D / (2 * std::sqrt(3.0)) + D},
        Expect{dem::SectionRule::Tributary, 5 * layer, 5 * row}}) {
    b.section = e.rule;
    const dem::SceneSetup s = dem::setup_bending(b);
    EXPECT_EQ(s.section, e.rule);
    EXPECT_NEAR(s.section_width, e.b1, 1e-12) << dem::to_string(e.rule);
    EXPECT_NEAR(s.section_height, e.h1, 1e-12) << dem::to_string(e.rule);
    EXPECT_NEAR(s.stress_per_force, 1.5 * b.span / (e.b1 * e.h1 * e.h1), 1e-6)
        << dem::to_string(e.rule);
  }
}

TEST(Scenes, BothTestsDefaultToTheSameSectionRule) {
  EXPECT_EQ(dem::CompressionScene{}.section, dem::BendingScene{}.section);
  EXPECT_EQ(dem::CompressionScene{}.section, dem::SectionRule::Tributary);
}

TEST(Scenes, BendingBeamSpanAndEq11) {
  dem::BendingScene b;
  const dem::SceneSetup s = dem::setup_bending(b);
  // 5 layers across the 52 mm width, 5 rows over the 60 mm height, 31 spheres along 500 mm,
  // less the 13 row ends without a mirror image (rows offset by 0, D/2 and D: 9, 12 and 4 rows).
  EXPECT_EQ(s.x.size(), 31u * 5 * 5 - 13);
  ASSERT_EQ(s.tools.size(), 3u);
  const auto& left = std::get<dem::Cylinder>(s.tools[0]);
  const auto& right = std::get<dem::Cylinder>(s.tools[1]);
  const auto& nose = std::get<dem::Cylinder>(s.tools[2]);
  EXPECT_NEAR(right.point.x() - left.point.x(), b.span, 1e-12);  // 25 D: no rounding
  EXPECT_EQ(s.span, b.span);
  EXPECT_NEAR(nose.point.x(), 0.5 * (left.point.x() + right.point.x()), 1e-12);
  EXPECT_GT(nose.point.z(), left.point.z());
  // Eq. 11 with the nominal section: sigma_f = 3/2 P S / (b1 h1^2).
  b.section = dem::SectionRule::Nominal;
  const dem::SceneSetup n = dem::setup_bending(b);
  const Real P = 1000;
  EXPECT_NEAR(P * n.stress_per_force, 1.5 * P * 0.400 / (0.052 * 0.060 * 0.060), 1e-6);
  // Tributary: 5 layers x sqrt(2/3) D by 5 rows x sqrt(3)/2 D.
  b.section = dem::SectionRule::Tributary;
  const dem::SceneSetup t = dem::setup_bending(b);
  const Real bw = 5 * std::sqrt(2.0 / 3) * b.diameter, h = 5 * std::sqrt(3.0) / 2 * b.diameter;
  EXPECT_NEAR(P * t.stress_per_force, 1.5 * P * 0.400 / (bw * h * h), 1e-6);
}

// Whether the mirror image about x = c of every centre is a centre (to 1e-6 D).
bool mirror_symmetric(const std::vector<dem::Vec3>& x, Real c, Real d) {
  const auto key = [d](const dem::Vec3& p) {
    return std::array<long long, 3>{std::llround(p.x() / (1e-6 * d)),
                                    std::llround(p.y() / (1e-6 * d)),
                                    std::llround(p.z() / (1e-6 * d))};
  };
  std::set<std::array<long long, 3>> keys;
  for (const dem::Vec3& p : x) keys.insert(key(p));
  for (const dem::Vec3& p : x)
    if (!keys.count(key(dem::Vec3(2 * c - p.x(), p.y(), p.z())))) return false;
  return true;
}

// The spheres a cylinder touches (gap below 1e-9 D).
std::vector<dem::Vec3> touched(const dem::SceneSetup& s, const dem::Cylinder& cyl) {
  std::vector<dem::Vec3> t;
  for (size_t i = 0; i < s.x.size(); ++i) {
    dem::Vec3 d = s.x[i] - cyl.point;
    d -= d.dot(cyl.axis) * cyl.axis;
    if (d.norm() - cyl.radius - s.radius[i] < 1e-9 * s.diameter) t.push_back(s.x[i]);
  }
  return t;
}

TEST(Scenes, BendingSampleAndToolsAreMirrorSymmetricAboutTheNose) {
  for (const dem::Lattice lattice : {dem::Lattice::HCP, dem::Lattice::FCC})
    for (const dem::BendingStacking stacking :
         {dem::BendingStacking::Width, dem::BendingStacking::Height})
      for (const Real d : {0.016, 0.012, 0.010, 0.008}) {
        dem::BendingScene b;
        b.lattice = lattice;
        b.stacking = stacking;
        b.diameter = d;
        SCOPED_TRACE(std::to_string(static_cast<int>(lattice)) + " " +
                     std::to_string(static_cast<int>(stacking)) + " D " + std::to_string(d));
        const dem::SceneSetup s = dem::setup_bending(b);
        const auto& left = std::get<dem::Cylinder>(s.tools[0]);
        const auto& right = std::get<dem::Cylinder>(s.tools[1]);
        const auto& nose = std::get<dem::Cylinder>(s.tools[2]);
        const Real c = nose.point.x();
        EXPECT_TRUE(mirror_symmetric(s.x, c, d));
        EXPECT_NEAR(left.point.x() + right.point.x(), 2 * c, 1e-12);
        EXPECT_NEAR(left.point.z(), right.point.z(), 1e-12);
        // The span: the whole number of D nearest the 400 mm asked for.
        EXPECT_NEAR(s.span, d * std::round(b.span / d), 1e-12);
        EXPECT_NEAR(right.point.x() - left.point.x(), s.span, 1e-12);
        EXPECT_EQ(s.span_requested, b.span);
        // Each tool touches the sample symmetrically about its own axis.
        for (const dem::Cylinder* tool : {&left, &right, &nose}) {
          const std::vector<dem::Vec3> t = touched(s, *tool);
          EXPECT_FALSE(t.empty());
          EXPECT_TRUE(mirror_symmetric(t, tool->point.x(), d));
        }
      }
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

// A symmetric beam under the symmetric load: the tools' reactions have no net component along
// the beam and its centre of mass does not move along it before the first break.
TEST(Scenes, SymmetricBeamIsNotPushedAlongItsLength) {
  // Its 200 mm span is nearest 7 D = 210 mm, which would put the supports under the outermost
  // spheres (7 D between them); 6 D keeps them D/2 inside.
  EXPECT_NEAR(dem::setup_bending(small_beam()).span, 6 * small_beam().diameter, 1e-12);
  for (const dem::BendingSupports supports :
       {dem::BendingSupports::Fixed, dem::BendingSupports::Roller}) {
    dem::BendingScene b = small_beam();
    b.supports = supports;
    dem::RunOptions o;
    o.snapshot_every = 50;
    const dem::Result r = dem::simulate(b, dem::Material{}, o);
    ASSERT_EQ(r.status, dem::Status::Ok) << r.message;
    ASSERT_FALSE(r.breaks.empty());
    EXPECT_LT(r.max_horizontal_reaction_fraction, 0.01);
    EXPECT_LT(r.contact_lost_step, 0);
    const auto centre_x = [&](const dem::Snapshot& snap) {
      Real sum = 0;
      for (const dem::Vec3& p : snap.position) sum += p.x();
      return sum / static_cast<Real>(snap.position.size());
    };
    int checked = 0;
    for (const dem::Snapshot& snap : r.snapshots) {
      if (snap.step >= r.breaks.front().step) break;
      // Softening bonds break the symmetry in the last digits and the beam then vibrates along
      // its length by about 1e-6 D. With the tools at the centroid of the full lattice instead,
      // this beam drifted 2.1 mm (0.07 D) before its first break, under a net horizontal tool
      // force of 4.5 % of P_max (14 % on rollers).
      EXPECT_NEAR(centre_x(snap), centre_x(r.snapshots.front()), 1e-5 * b.diameter)
          << "step " << snap.step;
      ++checked;
    }
    EXPECT_GT(checked, 10);
  }
}

// The break-location bookkeeping on breaks placed by hand.
TEST(Scenes, BreakLocationsAreCountedAgainstTheScenesFailureZones) {
  const dem::SceneSetup beam = dem::setup_bending(small_beam());
  Real z_lo = 1e9, z_hi = -1e9;
  for (const dem::Vec3& p : beam.x) {
    z_lo = std::min(z_lo, p.z());
    z_hi = std::max(z_hi, p.z());
  }
  const Real c = std::get<dem::Cylinder>(beam.tools[2]).point.x(), h = z_hi - z_lo + beam.diameter;
  const Real mid = (z_lo + z_hi) / 2, delta = 0.001;  // the nose has moved 1 mm at t = 1 s
  dem::Result r;
  r.curve.time = {0, 2};
  r.curve.displacement = {0, 2 * delta};
  const auto at = [](dem::Step step, Real x, Real z) {
    return dem::BreakEvent{step, static_cast<Real>(step), dem::BreakMode::Tension, 0,
                           dem::Vec3(x, 0, z)};
  };
  r.breaks = {at(1, c + 0.9 * h, mid - delta - 1e-4),  // tension zone
              at(1, c - 0.9 * h, mid - delta + 1e-4),  // above the displaced neutral axis
              at(1, c + 1.1 * h, z_lo),                // too far from mid-span
              at(1, c, z_lo),                          // tension zone
              at(2, c, z_lo)};                         // after the peak
  dem::locate_breaks(beam, 1, r);
  EXPECT_EQ(r.breaks_before_peak, 4);
  EXPECT_DOUBLE_EQ(r.tension_zone_break_fraction, 0.5);

  const dem::SceneSetup block = dem::setup_compression(small_compression());
  const Real bottom = std::get<dem::Plane>(block.tools[0]).point.z();
  const Real top = std::get<dem::Plane>(block.tools[1]).point.z() - delta;  // at t = 1 s
  const Real d = block.diameter;
  dem::Result q;
  q.curve = r.curve;
  q.breaks = {at(1, 0, bottom + 0.99 * d), at(1, 0, bottom + 1.01 * d), at(1, 0, top - 0.99 * d),
              at(1, 0, top - 1.01 * d), at(2, 0, bottom)};
  dem::locate_breaks(block, 1, q);
  EXPECT_EQ(q.breaks_before_peak, 4);
  EXPECT_EQ(q.breaks_near_platens_before_peak, 2);
  EXPECT_EQ(q.breaks_near_platens, 3);
  EXPECT_TRUE(std::isnan(q.tension_zone_break_fraction));
}

// loading_speed_scaling = "material": the speeds are for Table 1 and scale as
// sigma_n^b / sqrt(E rho), which keeps v sqrt(E rho) / sigma_n^b fixed.
TEST(Scenes, ToolSpeedFactorKeepsTheLoadingRateNumber) {
  const dem::Scene c = dem::CompressionScene{}, b = dem::BendingScene{};
  dem::Material m;
  EXPECT_EQ(dem::tool_speed_factor(c, m), 1.0);  // Table 1 is the reference: bit-identical runs
  EXPECT_EQ(dem::tool_speed_factor(b, m), 1.0);
  m.sigma_n = 2 * 0.74e6;
  EXPECT_DOUBLE_EQ(dem::tool_speed_factor(c, m), 2.0);
  m.youngs_modulus = 4e9;
  EXPECT_DOUBLE_EQ(dem::tool_speed_factor(b, m), 1.0);
  m.density = 4 * 920.0;
  EXPECT_DOUBLE_EQ(dem::tool_speed_factor(c, m), 0.5);
  dem::CompressionScene fixed;
  fixed.speed_scaling = dem::SpeedScaling::None;
  EXPECT_EQ(dem::tool_speed_factor(fixed, m), 1.0);
}

// The run reports the speeds it used: the scene's, times the factor, the approach under its cap.
TEST(Scenes, RunsReportTheScaledToolSpeeds) {
  dem::Material m;
  m.sigma_n = 0.37e6;
  m.sigma_s = 0.185e6;
  dem::CompressionScene c = small_compression();
  const dem::Result scaled = dem::simulate(c, m, dem::RunOptions{});
  EXPECT_DOUBLE_EQ(scaled.loading_speed, 0.5 * c.loading_speed);
  EXPECT_DOUBLE_EQ(scaled.approach_speed, 0.5 * c.approach_speed);
  c.speed_scaling = dem::SpeedScaling::None;
  const dem::Result fixed = dem::simulate(c, m, dem::RunOptions{});
  EXPECT_EQ(fixed.loading_speed, c.loading_speed);
  // The approach cap v sqrt(E rho) / sigma_n^b <= 0.065 binds at a fixed speed.
  EXPECT_NEAR(fixed.approach_speed, 0.065 * m.sigma_n / std::sqrt(m.youngs_modulus * m.density),
              1e-12);
  EXPECT_GT(scaled.steps, fixed.steps);  // the weaker bond now loads more slowly
}

TEST(Scenes, FailureModesShearInCompressionTensionInBending) {
  // The paper's Figs. 5-6: compression fails mostly in shear; bending breaks a far larger share
  // in tension. (With Eq. 8's shear stiffness lambda Ks a bond softened in tension keeps its
  // shear load and may finish in shear: at Table 1 the beam breaks 26 bonds in tension and 42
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
  // The shear breaks of bonds softened in tension first are a part of the shear breaks.
  std::printf(
      "[measure] Table 1 breaks up to the stop: compression %lld tension, %lld shear "
      "(%lld softened in tension first); bending %lld, %lld (%lld)\n",
      static_cast<long long>(c.broken_tension), static_cast<long long>(c.broken_shear),
      static_cast<long long>(c.broken_shear_softened), static_cast<long long>(b.broken_tension),
      static_cast<long long>(b.broken_shear), static_cast<long long>(b.broken_shear_softened));
  EXPECT_LE(c.broken_shear_softened, c.broken_shear);
  EXPECT_LE(b.broken_shear_softened, b.broken_shear);
  // Table 1 to the printed digit (docs/reproduction.md): an optimisation of the kernel that
  // changes any rounding shows here first (docs/performance.md keeps them bit-identical).
  EXPECT_EQ(c.steps, 6401);
  EXPECT_NEAR(c.peak_stress / 1e6, 2.146058520, 5e-10);  // tributary 100 x 86.6 mm
  EXPECT_EQ(b.steps, 6446);
  EXPECT_NEAR(b.peak_stress / 1e6, 1.314216707, 5e-10);
}

}  // namespace
