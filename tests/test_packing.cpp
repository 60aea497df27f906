// Lattices and bond topology (dem/packing.h, build_model): the docs/model.md 5.1 / 5.2 sample
// sizes, the 12-neighbour coordination of HCP and FCC, and a deterministic, sorted bond list.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "dem/model.h"
#include "dem/packing.h"

namespace {

using namespace dem;

// Centre-to-centre extents measured directly from the positions.
std::array<Real, 3> measured_extent(const std::vector<Vec3>& x) {
  Vec3 lo = x[0], hi = x[0];
  for (const Vec3& p : x) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return {hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]};
}

// Number of bonds of each particle.
std::vector<int> coordination(const std::vector<BondPair>& pairs, size_t n) {
  std::vector<int> z(n, 0);
  for (const BondPair& p : pairs) ++z[p.i], ++z[p.j];
  return z;
}

TEST(Packing, CompressionSampleExtents) {
  // docs/model.md 5.1: 5 x 5 x 15 HCP at D = 20 mm spans 100 x 75.05 x 228.6 mm centre to centre.
  const Real d = 0.020;
  const Counts n{5, 5, 15};
  const auto x = lattice_positions(Lattice::HCP, d, n);
  ASSERT_EQ(x.size(), 375u);
  const auto e = measured_extent(x);
  const Real ey = d * (4 * std::sqrt(3.0) / 2 + 1 / (2 * std::sqrt(3.0)));  // 75.06 mm
  const Real ez = d * 14 * std::sqrt(2.0 / 3);                              // 228.6 mm
  EXPECT_NEAR(e[0], 0.100, 1e-12);
  EXPECT_NEAR(e[1], ey, 1e-12);
  EXPECT_NEAR(e[1], 0.07505, 5e-5);
  EXPECT_NEAR(e[2], ez, 1e-12);
  EXPECT_NEAR(e[2], 0.2286, 5e-5);
  const auto f = lattice_extent(Lattice::HCP, d, n);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(f[a], e[a], 1e-15);
  // Minimum corner at the origin.
  Vec3 lo = x[0];
  for (const Vec3& p : x) lo = lo.cwiseMin(p);
  EXPECT_LT(lo.norm(), 1e-15);
}

TEST(Packing, CountsForBox) {
  EXPECT_EQ(counts_for_box(Lattice::HCP, 0.020, {0.100, 0.075, 0.2286}), (Counts{5, 5, 15}));
  // docs/model.md 5.2: bending box at D = 16 mm, lattice axes (length, height, width) =
  // (500, 60, 52).
  EXPECT_EQ(counts_for_box(Lattice::HCP, 0.016, {0.500, 0.060, 0.052}), (Counts{31, 5, 5}));
  // A count one larger along any axis no longer fits (the rule is "the largest that fits").
  const Real tol = 0.02 * 0.016;
  const std::array<Real, 3> box{0.500, 0.060, 0.052};
  for (int a = 0; a < 3; ++a) {
    Counts n{31, 5, 5};
    ++n[a];
    EXPECT_GT(lattice_extent(Lattice::HCP, 0.016, n)[a], box[a] + tol) << "axis " << a;
  }
}

TEST(Packing, NeighbourDistancesAreOneDiameter) {
  for (Lattice type : {Lattice::HCP, Lattice::FCC}) {
    const Real d = 0.01;
    const auto x = lattice_positions(type, d, {4, 4, 6});
    const std::vector<Real> r(x.size(), d / 2);
    for (const BondPair& p : touching_pairs(x, r, 1e-6))
      EXPECT_NEAR((x[p.j] - x[p.i]).norm(), d, 1e-12 * d);
    // No two spheres overlap.
    for (size_t i = 0; i < x.size(); ++i)
      for (size_t j = i + 1; j < x.size(); ++j) ASSERT_GT((x[j] - x[i]).norm(), d * (1 - 1e-9));
  }
}

// Every sphere at least two lattice steps from each face has the full 12 neighbours; nobody has
// more; the bond list is i < j, sorted and without duplicates.
void check_coordination(Lattice type) {
  const Counts n{7, 7, 8};
  const Real d = 0.02;
  const auto x = lattice_positions(type, d, n);
  const std::vector<Real> r(x.size(), d / 2);
  const auto pairs = touching_pairs(x, r, 1e-6);
  const auto z = coordination(pairs, x.size());
  int interior = 0;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const size_t p = (static_cast<size_t>(k) * n[1] + j) * n[0] + i;  // layer-major order
        EXPECT_LE(z[p], 12);
        if (i >= 2 && i < n[0] - 2 && j >= 2 && j < n[1] - 2 && k >= 2 && k < n[2] - 2) {
          EXPECT_EQ(z[p], 12) << "particle " << p << " (" << i << "," << j << "," << k << ")";
          ++interior;
        }
      }
  EXPECT_GT(interior, 0);
  for (size_t b = 0; b < pairs.size(); ++b) {
    EXPECT_LT(pairs[b].i, pairs[b].j);
    if (b > 0) {
      const auto& a = pairs[b - 1];
      const auto& c = pairs[b];
      EXPECT_TRUE(a.i < c.i || (a.i == c.i && a.j < c.j)) << "bond " << b << " out of order";
    }
  }
}

TEST(Packing, HcpInteriorHas12Bonds) {
  check_coordination(Lattice::HCP);
}
TEST(Packing, FccInteriorHas12Bonds) {
  check_coordination(Lattice::FCC);
}

TEST(Packing, HcpAndFccDifferOnlyFromTheThirdLayer) {
  // HCP stacks A B A B, FCC A B C: the first two layers coincide, the third does not.
  const Real d = 0.02;
  const auto h = lattice_positions(Lattice::HCP, d, {3, 3, 3});
  const auto f = lattice_positions(Lattice::FCC, d, {3, 3, 3});
  ASSERT_EQ(h.size(), f.size());
  for (size_t p = 0; p < 18; ++p) EXPECT_NEAR((h[p] - f[p]).norm(), 0, 1e-12);
  Real diff = 0;
  for (size_t p = 18; p < 27; ++p) diff = std::max(diff, (h[p] - f[p]).norm());
  EXPECT_GT(diff, 0.1 * d);
  // In HCP layer 2 sits right above layer 0.
  for (size_t p = 0; p < 9; ++p) {
    EXPECT_NEAR(h[p + 18].x(), h[p].x(), 1e-12);
    EXPECT_NEAR(h[p + 18].y(), h[p].y(), 1e-12);
  }
}

TEST(Packing, BuildModelBondsMatchTouchingPairs) {
  const Real d = 0.02;
  const auto x = lattice_positions(Lattice::HCP, d, {5, 5, 15});
  const std::vector<Real> r(x.size(), d / 2);
  const Model m = build_model(x, r, Material{}, 1e-6);
  const auto pairs = touching_pairs(x, r, 1e-6);
  ASSERT_EQ(m.bonds.size(), pairs.size());
  std::set<std::pair<Index, Index>> seen;
  for (size_t b = 0; b < pairs.size(); ++b) {
    EXPECT_EQ(m.bonds[b].i, pairs[b].i);
    EXPECT_EQ(m.bonds[b].j, pairs[b].j);
    EXPECT_TRUE(seen.insert({pairs[b].i, pairs[b].j}).second) << "duplicate bond " << b;
    EXPECT_NEAR(m.bonds[b].length0, d, 1e-12 * d);
  }
  // CSR adjacency lists each bond twice and agrees with bonded().
  EXPECT_EQ(m.bond_start.back(), static_cast<Index>(2 * m.bonds.size()));
  for (const BondParams& b : m.bonds) {
    EXPECT_TRUE(m.bonded(b.i, b.j));
    EXPECT_TRUE(m.bonded(b.j, b.i));
  }
  EXPECT_FALSE(m.bonded(0, 374));
  // Building twice gives the same topology (deterministic order).
  const Model m2 = build_model(x, r, Material{}, 1e-6);
  ASSERT_EQ(m2.bonds.size(), m.bonds.size());
  for (size_t b = 0; b < m.bonds.size(); ++b) {
    EXPECT_EQ(m2.bonds[b].i, m.bonds[b].i);
    EXPECT_EQ(m2.bonds[b].j, m.bonds[b].j);
  }
}

TEST(Packing, BondParametersFollowTable1) {
  // Two touching equal spheres: Kn = pi D E / 4, Ks = Kns = Kn / 2, A = pi R^2,
  // kb = Kn I / A, kt = Ks J / A (docs/model.md 2), F_max = A sigma_n,
  // u_max = F_max (1/Kn + 1/Kns).
  const Real d = 0.02, r = d / 2;
  const Material mat;
  const Model m = build_model({Vec3(0, 0, 0), Vec3(d, 0, 0)}, {r, r}, mat, 1e-6);
  ASSERT_EQ(m.bonds.size(), 1u);
  const BondParams& b = m.bonds[0];
  const Real area = kPi * r * r, inertia = kPi * std::pow(r, 4) / 4,
             polar = kPi * std::pow(r, 4) / 2;
  const Real kn = kPi * d * mat.youngs_modulus / 4;
  auto rel = [](Real a, Real e) { return std::abs(a - e) / std::abs(e); };
  EXPECT_LT(rel(b.kn, kn), 1e-14);
  EXPECT_LT(rel(b.ks, 0.5 * kn), 1e-14);
  EXPECT_LT(rel(b.kns, 0.5 * kn), 1e-14);
  EXPECT_LT(rel(b.area, area), 1e-14);
  EXPECT_LT(rel(b.kb, kn * inertia / area), 1e-14);
  EXPECT_LT(rel(b.kt, 0.5 * kn * polar / area), 1e-14);
  EXPECT_LT(rel(b.f_max, area * mat.sigma_n), 1e-14);
  EXPECT_LT(rel(b.u0, area * mat.sigma_n / kn), 1e-14);
  EXPECT_LT(rel(b.u_max, area * mat.sigma_n * (1 / kn + 2 / kn)), 1e-14);
  EXPECT_LT(rel(b.edge_bend, r / inertia), 1e-14);
  EXPECT_LT(rel(b.edge_twist, r / polar), 1e-14);
  EXPECT_LT(rel(b.shear_strength, mat.sigma_s), 1e-14);
  const Real mass = mat.density * 4.0 / 3.0 * kPi * r * r * r;
  EXPECT_LT(rel(m.particles.mass[0], mass), 1e-14);
  EXPECT_LT(rel(1 / m.particles.inv_inertia[0], 0.4 * mass * r * r), 1e-14);

  // Unequal spheres: disk radius min(Ra, Rb), Kn = E A / (Ra + Rb).
  const Real ra = 0.01, rb = 0.006;
  const Model u = build_model({Vec3(0, 0, 0), Vec3(ra + rb, 0, 0)}, {ra, rb}, mat, 1e-6);
  ASSERT_EQ(u.bonds.size(), 1u);
  EXPECT_LT(rel(u.bonds[0].area, kPi * rb * rb), 1e-14);
  EXPECT_LT(rel(u.bonds[0].kn, mat.youngs_modulus * kPi * rb * rb / (ra + rb)), 1e-14);
}

TEST(Packing, GapToleranceDecidesBonding) {
  const Real d = 0.02, r = d / 2;
  // A gap of 1e-7 of the radius sum bonds at tol 1e-6; a gap of 1e-5 does not.
  EXPECT_EQ(touching_pairs({Vec3(0, 0, 0), Vec3(d * (1 + 1e-7), 0, 0)}, {r, r}, 1e-6).size(), 1u);
  EXPECT_EQ(touching_pairs({Vec3(0, 0, 0), Vec3(d * (1 + 1e-5), 0, 0)}, {r, r}, 1e-6).size(), 0u);
}

}  // namespace
