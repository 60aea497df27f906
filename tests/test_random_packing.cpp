// Dense random packings (dem/random_packing.h): sizes as drawn, inside the box, no overlaps, the
// porosity and coordination of dense random packings, isotropic bond directions, the same
// packing for the same seed, a bonded packing that stays at rest, the box's jamming point
// reached at every size (against a scan of the draw fraction), and loaded faces seated flat.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "dem/cell_grid.h"
#include "dem/model.h"
#include "dem/random.h"
#include "dem/random_packing.h"
#include "dem/simulation.h"

namespace {

using namespace dem;

constexpr Real kBondTolerance = 0.01;  // gap / (Ra + Rb) below which spheres are bonded

RandomPackingSpec small_box(std::uint64_t seed = 1) {
  RandomPackingSpec s;
  s.box = Vec3(0.060, 0.060, 0.090);
  s.d_min = 0.008;
  s.d_max = 0.012;
  s.seed = seed;
  return s;
}

const RandomPacking& small_packing() {
  static const RandomPacking p = pack_random(small_box());
  return p;
}

// Porosity of the box [lo, hi], by sampling points: the fraction outside every sphere.
Real sampled_porosity(const RandomPacking& p, const Vec3& lo, const Vec3& hi, int samples) {
  CellGrid grid(p.x, 2 * *std::max_element(p.radius.begin(), p.radius.end()));
  Rng rng(7);
  int solid = 0;
  for (int k = 0; k < samples; ++k) {
    Vec3 q;
    for (int a = 0; a < 3; ++a) q[a] = lo[a] + (hi[a] - lo[a]) * rng.uniform();
    bool inside = false;
    grid.for_each_near(q, [&](Index j) { inside = inside || (p.x[j] - q).norm() < p.radius[j]; });
    solid += inside;
  }
  return 1 - static_cast<Real>(solid) / samples;
}

TEST(RandomPacking, SizesInsideTheRangeAndSpheresInsideTheBox) {
  const RandomPackingSpec s = small_box();
  const RandomPacking& p = small_packing();
  ASSERT_GT(p.x.size(), 100u);
  const Real slack = 1e-3 * s.d_max;  // the quench stops below 1e-3 mean diameters of overlap
  for (size_t i = 0; i < p.x.size(); ++i) {
    EXPECT_GE(2 * p.radius[i], s.d_min);
    EXPECT_LE(2 * p.radius[i], s.d_max);
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(p.x[i][a] - p.radius[i], -slack);
      EXPECT_LE(p.x[i][a] + p.radius[i], s.box[a] + slack);
    }
  }
  // The quench leaves overlaps below 1e-3 mean diameters; seating the loaded faces moves their
  // spheres by up to 1 % of their diameter, which may press them up to 0.2 % of D into a
  // neighbour (bonded, at that length, so stress-free).
  EXPECT_LT(p.max_overlap, 3e-3);
}

TEST(RandomPacking, PorosityAndCoordinationOfADenseRandomPacking) {
  // Dense random sphere packings: porosity 0.36-0.40 away from walls (random close packing
  // 0.36, Scott and Kilgour 1969), 5-6 contacts per sphere within a small gap tolerance.
  RandomPackingSpec s = small_box();
  s.box = Vec3(0.100, 0.075, 0.150);
  const RandomPacking p = pack_random(s);
  const Real margin = s.d_max;
  const Real interior =
      sampled_porosity(p, Vec3::Constant(margin), s.box - Vec3::Constant(margin), 100000);
  EXPECT_GT(interior, 0.35);
  EXPECT_LT(interior, 0.41);
  const auto bonds = touching_pairs(p.x, p.radius, kBondTolerance);
  const PackingStats st = packing_stats(p.x, p.radius, bonds, s.box.prod());
  EXPECT_GT(st.porosity, interior);  // the wall layers are looser than the bulk
  EXPECT_LT(st.porosity, 0.46);
  EXPECT_GT(st.coordination, 5.0);
  EXPECT_LT(st.coordination, 6.5);
  // Isotropic: within three times what chance gives for this many directions.
  EXPECT_LT(st.fabric_anisotropy, 3 * 7 / std::sqrt(static_cast<Real>(bonds.size())));
}

TEST(RandomPacking, FabricAnisotropyOfKnownDirectionSets) {
  // Bonds only along x: F = diag(1, 0, 0), a = 15/2 dev F, sqrt(3/2 a:a) = 7.5.
  const std::vector<Vec3> x{Vec3::Zero(), Vec3(1, 0, 0), Vec3(2, 0, 0)};
  const std::vector<Real> r(3, 0.5);
  const PackingStats line = packing_stats(x, r, {{0, 1}, {1, 2}}, 10);
  EXPECT_NEAR(line.fabric_anisotropy, 7.5, 1e-12);
  EXPECT_NEAR(line.coordination, 4.0 / 3, 1e-12);
  // Bonds along the three axes: F = I / 3, isotropic.
  const std::vector<Vec3> y{Vec3::Zero(), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  const PackingStats axes =
      packing_stats(y, std::vector<Real>(4, 0.5), {{0, 1}, {0, 2}, {0, 3}}, 10);
  EXPECT_NEAR(axes.fabric_anisotropy, 0, 1e-12);
  EXPECT_NEAR(axes.porosity, 1 - 4 * (4.0 / 3 * kPi * 0.125) / 10, 1e-12);
}

TEST(RandomPacking, SameSeedSamePackingOtherSeedAnother) {
  const RandomPacking& a = small_packing();
  const RandomPacking b = pack_random(small_box(1));
  ASSERT_EQ(a.x.size(), b.x.size());
  for (size_t i = 0; i < a.x.size(); ++i) {
    EXPECT_EQ(a.x[i], b.x[i]);
    EXPECT_EQ(a.radius[i], b.radius[i]);
  }
  const RandomPacking c = pack_random(small_box(2));
  EXPECT_NE(a.x[0], c.x[0]);
}

// Median distance between spheres adjacent in memory [m].
Real median_step(const std::vector<Vec3>& x) {
  std::vector<Real> d;
  for (size_t i = 1; i < x.size(); ++i) d.push_back((x[i] - x[i - 1]).norm());
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

// The (x, y, z, radius) of every sphere, sorted: equal for two orders of one packing.
std::vector<std::array<Real, 4>> spheres_sorted(const RandomPacking& p) {
  std::vector<std::array<Real, 4>> s;
  for (size_t i = 0; i < p.x.size(); ++i)
    s.push_back({p.x[i].x(), p.x[i].y(), p.x[i].z(), p.radius[i]});
  std::sort(s.begin(), s.end());
  return s;
}

TEST(RandomPacking, SpheresAreInSpatialOrder) {
  const RandomPacking& p = small_packing();
  const Real d = small_box().d_min + small_box().d_max;  // twice the mean diameter
  // Cells of one mean diameter in (z, y, x) order: the cell of each sphere never goes back.
  const Real cell = d / 2;
  auto cell_of = [&](const Vec3& c) {
    return std::array<Real, 3>{std::floor(c.z() / cell), std::floor(c.y() / cell),
                               std::floor(c.x() / cell)};
  };
  for (size_t i = 1; i < p.x.size(); ++i) EXPECT_LE(cell_of(p.x[i - 1]), cell_of(p.x[i])) << i;
  // The same spheres in a random order (as drawn) are a box apart; in order, a diameter apart.
  RandomPacking shuffled = p;
  Rng rng(3);
  for (size_t i = p.x.size() - 1; i > 0; --i) {
    const size_t j = static_cast<size_t>(rng.uniform() * static_cast<Real>(i + 1)) % (i + 1);
    std::swap(shuffled.x[i], shuffled.x[j]);
    std::swap(shuffled.radius[i], shuffled.radius[j]);
  }
  EXPECT_GT(median_step(shuffled.x), 1.5 * d);
  EXPECT_LT(median_step(p.x), d / 2 * 1.5);
  // Ordering the shuffled packing gives back the same spheres, in spatial order.
  RandomPacking ordered = shuffled;
  order_spatially(ordered, cell);
  EXPECT_EQ(spheres_sorted(ordered), spheres_sorted(p));
  EXPECT_LT(median_step(ordered.x), d / 2 * 1.5);
  // Ordering an ordered packing keeps it as it is (stable within a cell).
  RandomPacking again = p;
  order_spatially(again, cell);
  EXPECT_EQ(again.x, p.x);
  EXPECT_EQ(again.radius, p.radius);
}

TEST(RandomPacking, MonodisperseAndLognormalSizes) {
  RandomPackingSpec s = small_box();
  s.distribution = SizeDistribution::Monodisperse;
  s.d_max = s.d_min;
  for (Real r : pack_random(s).radius) EXPECT_EQ(2 * r, s.d_min);
  s.distribution = SizeDistribution::Lognormal;
  s.d_max = 0.016;
  const RandomPacking p = pack_random(s);
  Real log_mean = 0;
  for (Real r : p.radius) {
    EXPECT_GE(2 * r, s.d_min);
    EXPECT_LE(2 * r, s.d_max);
    log_mean += std::log(2 * r);
  }
  // Median sqrt(d_min d_max), clipped symmetrically in ln D: the mean of ln D stays near it.
  EXPECT_NEAR(log_mean / static_cast<Real>(p.radius.size()), std::log(std::sqrt(s.d_min * s.d_max)),
              0.05);
}

TEST(RandomPacking, BondedPackingLeftAloneStaysAtRest) {
  const RandomPacking& p = small_packing();
  Model m = build_model(p.x, p.radius, Material{}, kBondTolerance);
  ASSERT_GT(m.bonds.size(), p.x.size());
  StepSettings st;
  st.damping = Damping::None;
  Simulation sim(std::move(m), p.x, st);
  sim.set_dt(1e-7);
  for (int k = 0; k < 200; ++k) sim.step();
  Real moved = 0;
  for (size_t i = 0; i < p.x.size(); ++i)
    moved = std::max(moved, (sim.state().x[i] - p.x[i]).norm());
  EXPECT_LT(moved, 1e-12 * small_box().d_min);
  EXPECT_EQ(sim.state().broken_tension + sim.state().broken_shear, 0);
}

// A box of n0 x n1 x n2 mean diameters (10 mm, sizes 8-12 mm).
RandomPackingSpec box_of(Real n0, Real n1, Real n2, std::uint64_t seed = 1) {
  RandomPackingSpec s = small_box(seed);
  s.box = Vec3(n0, n1, n2) * 0.010;
  return s;
}

Real solid_fraction(const RandomPacking& p, const Vec3& box) {
  Real v = 0;
  for (Real r : p.radius) v += 4.0 / 3.0 * kPi * r * r * r;
  return v / box.prod();
}

// The bisection lands on the densest draw that relaxes, whatever the box's size: against a scan of
// fresh draws 0.001 apart around it (the slower reference), the densest relaxed draw of the scan
// is within 0.005 of the packing's solid fraction. Boxes of 8, 15 and 25 D (small across, to
// keep the test short) jam at different fractions, each found.
TEST(RandomPacking, EveryBoxIsPackedAtTheDensestDrawThatRelaxes) {
  for (const Vec3& n : {Vec3(8, 8, 8), Vec3(15, 4, 4), Vec3(25, 4, 4)}) {
    const RandomPackingSpec s = box_of(n.x(), n.y(), n.z());
    const RandomPacking p = pack_random(s);
    const Real phi = solid_fraction(p, s.box);
    EXPECT_NEAR(phi, p.protocol.draw_fraction, 0.002) << n.x();  // one sphere over the draw
    EXPECT_GE(p.protocol.trials, 12);
    EXPECT_GT(p.protocol.fire_iterations, p.iterations);
    Real densest = 0;
    RandomPacking trial;
    for (Real f = p.protocol.draw_fraction - 0.015; f < p.protocol.draw_fraction + 0.02; f += 0.001)
      if (quench_draw(s, f, trial)) densest = std::max(densest, f);
    std::printf(
        "[measure] box %g x %g x %g D: %zu spheres, draw fraction %.4f (%d quenches, %lld "
        "FIRE iterations), solid fraction %.4f; densest relaxed draw of the scan %.4f\n",
        n.x(), n.y(), n.z(), p.x.size(), p.protocol.draw_fraction, p.protocol.trials,
        p.protocol.fire_iterations, phi, densest);
    EXPECT_NEAR(phi, densest, 0.005) << n.x();
  }
}

// The wall layer of a packing at its jamming point: the spheres 0.5-1 D from a face of a
// 15 x 15 x 4 D box and at least 2 D from the others (away from edges) have >= 5.3 bonds each.
TEST(RandomPacking, TheWallLayerIsAsConnectedAsAJammedPackingAllows) {
  const RandomPackingSpec s = box_of(15, 15, 4);
  const RandomPacking p = pack_random(s);
  const auto bonds = touching_pairs(p.x, p.radius, kBondTolerance);
  std::vector<int> z(p.x.size(), 0);
  for (const BondPair& b : bonds) ++z[b.i], ++z[b.j];
  const Real d = 0.010;
  Real sum = 0, count = 0;
  for (size_t i = 0; i < p.x.size(); ++i) {
    const Real to_face = std::min(p.x[i].z(), s.box.z() - p.x[i].z());
    const Real to_sides =
        std::min({p.x[i].x(), s.box.x() - p.x[i].x(), p.x[i].y(), s.box.y() - p.x[i].y()});
    if (to_face >= 0.5 * d && to_face < d && to_sides >= 2 * d) sum += z[i], count += 1;
  }
  ASSERT_GT(count, 50);
  const auto by_wall = coordination_by_wall_distance(p.x, bonds, s.box, d / 2, 4);
  std::printf(
      "[measure] 15 x 15 x 4 D: wall layer (0.5-1 D, away from edges) %.3f bonds per "
      "sphere over %g spheres; by wall distance (D / 2 bins) %.2f %.2f %.2f %.2f\n",
      sum / count, count, by_wall[0], by_wall[1], by_wall[2], by_wall[3]);
  EXPECT_GE(sum / count, 5.3);
}

// The loaded faces (z = 0 and the top, tilted or not) are flat: every sphere within the bond gap
// tolerance of one touches it exactly, so a tool meets them all at once at any stiffness.
TEST(RandomPacking, SpheresOnTheLoadedFacesTouchThem) {
  for (Real tilt : {0.0, 0.02}) {
    RandomPackingSpec s = small_box();
    s.top_tilt = tilt;
    const RandomPacking p = pack_random(s);
    const Vec3 normal(std::sin(tilt), 0, -std::cos(tilt));
    int bottom = 0, top = 0;
    for (size_t i = 0; i < p.x.size(); ++i) {
      const Real r = p.radius[i];
      const Real gap_bottom = p.x[i].z() - r;
      const Real gap_top = normal.dot(p.x[i] - Vec3(s.box.x() / 2, 0, s.box.z())) - r;
      for (Real gap : {gap_bottom, gap_top})
        if (std::abs(gap) < kBondTolerance * 2 * r) EXPECT_LT(std::abs(gap), 1e-12 * r) << i;
      bottom += std::abs(gap_bottom) < 1e-12 * r;
      top += std::abs(gap_top) < 1e-12 * r;
    }
    // A face of 6 x 6 D holds a few dozen spheres against it.
    EXPECT_GT(bottom, 10) << tilt;
    EXPECT_GT(top, 10) << tilt;
  }
}

// The interior solid fraction counts the spheres whose centres lie in [margin, box - margin], over
// that box's volume; a margin that leaves no interior gives NaN.
TEST(RandomPacking, InteriorSolidFractionOfKnownCentres) {
  const std::vector<Vec3> x{Vec3(2, 2, 2), Vec3(0.5, 0.5, 0.5), Vec3(1, 2, 2), Vec3(2.9, 2, 2),
                            Vec3(3.1, 2, 2)};
  const std::vector<Real> r(x.size(), 0.5);
  const Vec3 box(4, 4, 4);
  EXPECT_NEAR(interior_solid_fraction(x, r, box, 1), 3 * (4.0 / 3 * kPi * 0.125) / 8, 1e-12);
  EXPECT_TRUE(std::isnan(interior_solid_fraction(x, r, box, 2)));
}

// The packing's hook (dem/packing_progress.h) hears every trial in the order tried, its quench
// as it goes on and its end; the last trial's densest relaxed draw is the packing's, the ends'
// iterations add up to the protocol's, and the packing is the same as without the hook.
TEST(RandomPacking, TheHookHearsEveryTrialAndLeavesThePackingAlone) {
  std::vector<PackingTrial> heard;
  const RandomPacking p =
      pack_random(small_box(), [&](const PackingTrial& t) { heard.push_back(t); });
  const RandomPacking& alone = small_packing();
  ASSERT_EQ(p.x.size(), alone.x.size());
  for (size_t i = 0; i < p.x.size(); ++i) {
    EXPECT_EQ(p.x[i], alone.x[i]);
    EXPECT_EQ(p.radius[i], alone.radius[i]);
  }
  std::vector<PackingTrial> ends;
  int quenching = 0;
  long long iterations = 0;
  for (size_t k = 0; k < heard.size(); ++k) {
    const PackingTrial& t = heard[k];
    if (t.state == TrialState::Quenching) {
      ++quenching;
      EXPECT_EQ(t.fire_iterations % 10, 0);  // reported at every 10th iteration
      ASSERT_LT(k + 1, heard.size());        // and its trial goes on: its end comes later
      EXPECT_EQ(heard[k + 1].trial, t.trial);
      EXPECT_GT(heard[k + 1].fire_iterations, t.fire_iterations);
      continue;
    }
    ends.push_back(t);
    EXPECT_EQ(t.trial, static_cast<int>(ends.size()));  // 1, 2, ...: one end per trial
    EXPECT_EQ(t.last, t.trial == p.protocol.trials);
    if (t.state == TrialState::Relaxed) {
      EXPECT_GE(t.densest_relaxed, t.draw_fraction);
    }
    if (ends.size() > 1) {
      EXPECT_GE(t.densest_relaxed, ends[ends.size() - 2].densest_relaxed);
    }
    iterations += t.fire_iterations;
  }
  EXPECT_GT(quenching, 0);  // some quench runs past 10 iterations
  ASSERT_EQ(static_cast<int>(ends.size()), p.protocol.trials);
  EXPECT_TRUE(ends.back().last);
  EXPECT_EQ(ends.back().densest_relaxed, p.protocol.draw_fraction);
  EXPECT_EQ(iterations, p.protocol.fire_iterations);
}

TEST(RandomPacking, ImpossibleSpecsNameTheirField) {
  RandomPackingSpec s = small_box();
  s.d_max = 0.5 * s.d_min;
  EXPECT_THROW(pack_random(s), std::invalid_argument);
  s = small_box();
  s.d_max = 0.2;  // larger than the box
  try {
    pack_random(s);
    FAIL() << "a sphere larger than the box was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("d_max"), std::string::npos) << e.what();
  }
  s = small_box();
  s.fraction_tolerance = 0.8;
  EXPECT_THROW(pack_random(s), std::invalid_argument);
}

}  // namespace
