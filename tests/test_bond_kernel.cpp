// The bond and contact kernels (dem/bond_kernel.h, dem/contact_kernel.h) at every lane width
// this CPU runs (2 SSE2, 4 AVX2, 8 AVX-512F) must give bit for bit what the scalar laws give
// pair by pair, in every state (bonds elastic, softening, breaking in tension and in shear;
// contacts apart, sticking and sliding; with and without viscous damping), and a whole
// simulation must not depend on the width.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "dem/bond_kernel.h"
#include "dem/bond_law.h"
#include "dem/contact_kernel.h"
#include "dem/contact_law.h"
#include "dem/model.h"
#include "dem/pair_kinematics.h"
#include "dem/random.h"
#include "dem/simulate.h"
#include "dem/simulation.h"

namespace {

using namespace dem;

bool same_bits(Real a, Real b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// Two touching D = 20 mm spheres with the Table 1 material (or a variant).
BondParams pair_bond(const Material& mat) {
  const Model m = build_model({Vec3(0, 0, 0), Vec3(0.020, 0, 0)}, {0.010, 0.010}, mat, 1e-6);
  EXPECT_EQ(m.bonds.size(), 1u);
  return m.bonds.at(0);
}

// Random particles and bonds between them, with random history, as kernel columns.
struct Block {
  std::vector<Real> x, v, w;
  std::vector<Index> i, j;
  std::vector<Real> columns;
  std::vector<std::int64_t> events;
  Index stride = 0;
  BondKernelArgs args(Real dt, Real zeta) {
    return {x.data(),       v.data(), w.data(),      i.data(), j.data(),
            columns.data(), stride,   events.data(), dt,       zeta};
  }
  Real& at(int c, Index k) { return columns[static_cast<std::size_t>(c) * stride + k]; }
};

Block random_block(Index particles, Index bonds, Rng& rng) {
  Material mat;
  mat.mu_b = 0.3;
  const BondParams p0 = pair_bond(mat);
  const Real r = 0.5 * p0.length0;
  Block b;
  b.stride = bonds;  // a multiple of kMaxLanes
  for (Index q = 0; q < particles; ++q) {
    // Near the sites of a line of touching spheres, so that neighbours are bonded at length0.
    const Real jitter = 1.5 * p0.u_max;
    b.x.insert(b.x.end(), {q * p0.length0 + jitter * rng.symmetric(), jitter * rng.symmetric(),
                           jitter * rng.symmetric()});
    for (int c = 0; c < 3; ++c) b.v.push_back(0.01 * rng.symmetric());
    for (int c = 0; c < 3; ++c) b.w.push_back(0.01 / r * rng.symmetric());
  }
  b.columns.assign(static_cast<std::size_t>(kBondColumns) * b.stride, 0);
  b.events.assign(b.stride, -1);
  for (Index k = 0; k < bonds; ++k) {
    const Index first = static_cast<Index>(rng.uniform() * (particles - 1));
    b.i.push_back(first);
    b.j.push_back(first + 1);
    const Real strength = 0.5 + rng.uniform();
    const Real u_hist = rng.uniform() < 0.5 ? 0 : rng.uniform() * p0.u_max;
    // The last step's normal: the current one tilted a little.
    Vec3 n(b.x[3 * (first + 1)] - b.x[3 * first], b.x[3 * first + 4] - b.x[3 * first + 1],
           b.x[3 * first + 5] - b.x[3 * first + 2]);
    n = (n.normalized() + Vec3(rng.symmetric(), rng.symmetric(), rng.symmetric()) * 1e-3)
            .normalized();
    Vec3 shear = Vec3(rng.symmetric(), rng.symmetric(), rng.symmetric()) * p0.f_max;
    shear -= n * n.dot(shear);
    const Vec3 bend = Vec3(rng.symmetric(), rng.symmetric(), rng.symmetric()) * (p0.f_max * r / 4);
    const Real values[kBondColumns] = {r,
                                       r,
                                       p0.length0,
                                       p0.kn,
                                       p0.ks,
                                       p0.kb,
                                       p0.kt,
                                       p0.area,
                                       p0.edge_twist,
                                       p0.bend_to_extension,
                                       p0.f_max,
                                       p0.u0,
                                       p0.u_max,
                                       p0.kns,
                                       p0.shear_strength * strength,
                                       p0.mu_b,
                                       1e-3 * rng.uniform(),
                                       1e-3 * rng.uniform(),
                                       n.x(),
                                       n.y(),
                                       n.z(),
                                       shear.x(),
                                       shear.y(),
                                       shear.z(),
                                       bend.x(),
                                       bend.y(),
                                       bend.z(),
                                       rng.symmetric() * p0.f_max * r / 4,
                                       u_hist,
                                       secant_factor(p0, u_hist),
                                       0,
                                       0,
                                       0,
                                       0,
                                       0,
                                       0,
                                       0,
                                       0,
                                       0};
    for (int c = 0; c < kBondColumns; ++c) b.at(c, k) = values[c];
  }
  return b;
}

// The same bond through pair_kinematics and bond_law on Real.
struct ScalarBond {
  Real history[kHistoryColumns];
  Real load[9];  // force on j, torque on i, torque on j
  std::int64_t events;
};
ScalarBond scalar_bond(Block& b, Index k, Real dt, Real zeta, bool viscous) {
  const auto col = [&](int c) { return b.at(c, k); };
  const auto v3at = [](const std::vector<Real>& a, Index q) {
    return V3<Real>{a[3 * q], a[3 * q + 1], a[3 * q + 2]};
  };
  const Index i = b.i[k], j = b.j[k];
  const struct {
    Real length0, kn, ks, kb, kt, area, edge_twist, bend_to_extension, f_max, u0, u_max, kns,
        shear_strength, mu_b;
  } p{col(kColLength0),
      col(kColKn),
      col(kColKs),
      col(kColKb),
      col(kColKt),
      col(kColArea),
      col(kColEdgeTwist),
      col(kColBendToExtension),
      col(kColFmax),
      col(kColU0),
      col(kColUmax),
      col(kColKns),
      col(kColShearStrength),
      col(kColMuB)};
  const PairKinematics<Real> g = pair_kinematics(
      v3at(b.x, i), v3at(b.x, j), v3at(b.v, i), v3at(b.v, j), v3at(b.w, i), v3at(b.w, j),
      col(kColRi), col(kColRj), V3<Real>{col(kColNx), col(kColNy), col(kColNz)}, dt);
  BondHistory<Real> h{{col(kColShearX), col(kColShearY), col(kColShearZ)},
                      {col(kColBendX), col(kColBendY), col(kColBendZ)},
                      col(kColTwist),
                      col(kColUHist),
                      col(kColSecant)};
  const bool was_softening = h.u_hist > p.u0;
  BondStep<Real> r = bond_law(p, h, g.k);
  if (viscous) {
    const V3<Real>& n = g.k.normal;
    const Real vn = dot(n, g.v_rel);
    const V3<Real> vt = g.v_rel - vn * n;
    r.force = r.force + -2 * zeta * (col(kColViscN) * vn * n + col(kColViscS) * vt);
  }
  const V3<Real> arm = -cross(g.k.normal, r.force);
  const V3<Real> tj = g.a_j * arm + r.moment, ti = g.a_i * arm - r.moment;
  const bool starts = !was_softening && (h.u_hist > p.u0 || r.tension || r.shear);
  return {{g.k.normal.x, g.k.normal.y, g.k.normal.z, h.shear.x, h.shear.y, h.shear.z, h.bend.x,
           h.bend.y, h.bend.z, h.twist, h.u_hist, h.secant},
          {r.force.x, r.force.y, r.force.z, ti.x, ti.y, ti.z, tj.x, tj.y, tj.z},
          (r.tension ? kEventTension : 0) | (r.shear ? kEventShear : 0) |
              (starts ? kEventStartsSoftening : 0)};
}

TEST(BondKernel, EveryWidthGivesTheBitsOfTheScalarLaw) {
  const std::vector<int> widths = available_lane_widths();
  ASSERT_FALSE(widths.empty());
  EXPECT_EQ(widths.front(), 2);
  std::printf("[measure] lane widths on this CPU:");
  for (int w : widths) std::printf(" %d", w);
  std::printf("\n");
  const Real dt = 1e-6, zeta = 0.05;
  for (bool viscous : {false, true}) {
    Rng rng(viscous ? 11 : 7);
    const Block start = random_block(200, 8 * 250, rng);
    int seen[3] = {0, 0, 0};  // intact, tension, shear
    for (int width : widths) {
      Block b = start, reference = start;
      const BondKernelArgs args = b.args(dt, zeta);
      bond_kernel(width, viscous)(args, 0, b.stride);
      for (Index k = 0; k < b.stride; ++k) {
        const ScalarBond s = scalar_bond(reference, k, dt, zeta, viscous);
        ASSERT_EQ(b.events[k], s.events) << "width " << width << " bond " << k;
        for (int c = 0; c < kHistoryColumns; ++c)
          ASSERT_TRUE(same_bits(b.at(kFirstHistoryColumn + c, k), s.history[c]))
              << "width " << width << " bond " << k << " history column " << c;
        if (s.events & (kEventTension | kEventShear)) {
          ++seen[s.events & kEventTension ? 1 : 2];
          continue;  // the load of a breaking bond is not applied
        }
        ++seen[0];
        for (int c = 0; c < 9; ++c)
          ASSERT_TRUE(same_bits(b.at(kColFx + c, k), s.load[c]))
              << "width " << width << " bond " << k << " load " << c;
      }
    }
    // Every path was taken.
    EXPECT_GT(seen[0], 100) << viscous;
    EXPECT_GT(seen[1], 100) << viscous;
    EXPECT_GT(seen[2], 10) << viscous;
  }
}

// Random contacts, each between a pair of particles of its own: searched pairs and broken
// bonds (touching at a rest distance), apart or overlapping, with a shear spring below and above
// the Coulomb limit, and the last normal tilted a little.
struct ContactBlock {
  State s;
  Particles pp;
};
ContactBlock random_contacts(Index contacts, Real kn, Real mu, Rng& rng) {
  ContactBlock b;
  const auto random_vec = [&] { return Vec3(rng.symmetric(), rng.symmetric(), rng.symmetric()); };
  for (Index m = 0; m < contacts; ++m) {
    const Real ri = 0.008 + 0.004 * rng.uniform(), rj = 0.008 + 0.004 * rng.uniform();
    const Vec3 n = random_vec().normalized();
    const Real reach = ri + rj;
    const Real distance = reach * (1 + 0.01 * rng.symmetric());
    const Vec3 xi = 0.5 * random_vec();
    b.s.x.insert(b.s.x.end(), {xi, xi + distance * n});
    for (int q = 0; q < 2; ++q) {
      b.s.v.push_back(0.01 * random_vec());
      b.s.w.push_back(1.0 * random_vec());
    }
    b.pp.radius.insert(b.pp.radius.end(), {ri, rj});
    b.pp.inv_mass.insert(b.pp.inv_mass.end(),
                         {1 / (0.01 + rng.uniform()), 1 / (0.01 + rng.uniform())});
    Contact c;
    c.i = 2 * m;
    c.j = 2 * m + 1;
    c.from_bond = rng.uniform() < 0.3;
    c.rest = c.from_bond ? reach * (1 + 0.01 * rng.symmetric()) : 0;
    c.kn = kn * (0.5 + rng.uniform());
    c.ks = 0.4 * c.kn;
    c.normal = (n + 1e-3 * random_vec()).normalized();
    // Up to twice the Coulomb limit of an overlap of 1 % of the reach.
    const Vec3 shear = random_vec().normalized() * (2 * rng.uniform() * mu * c.kn * 0.01 * reach);
    c.shear = shear - c.normal * c.normal.dot(shear);
    b.s.contacts.push_back(c);
  }
  return b;
}

// The same contact through pair_kinematics and frictional_contact on Real: the new normal and
// shear spring, then the load (force on j, torques on i and on j). `state` counts the paths:
// 0 apart, 1 sticking, 2 sliding.
struct ScalarContact {
  Real history[6];
  Real load[9];
  int state;
};
ScalarContact scalar_contact(const ContactBlock& b, const Contact& c, Real dt, Real mu, Real zeta,
                             bool viscous) {
  const State& s = b.s;
  const Real ri = b.pp.radius[c.i], rj = b.pp.radius[c.j];
  const PairKinematics<Real> g =
      pair_kinematics(v3(s.x[c.i]), v3(s.x[c.j]), v3(s.v[c.i]), v3(s.v[c.j]), v3(s.w[c.i]),
                      v3(s.w[c.j]), ri, rj, v3(c.normal), dt);
  const Real overlap = (c.from_bond ? c.rest : ri + rj) - g.k.distance;
  V3<Real> shear = v3(c.shear);
  const V3<Real> trial = carry_with_frame(shear, g.k.normal, frame_rotation(g.k)) - c.ks * g.k.slip;
  const Real limit = mu * c.kn * overlap;
  const int state = overlap <= 0 ? 0 : dot(trial, trial) > limit * limit ? 2 : 1;
  V3<Real> force = frictional_contact(c.kn, c.ks, mu, overlap, g.k, shear);
  if (viscous && overlap > 0) {
    const Real m_eff = 1 / (b.pp.inv_mass[c.i] + b.pp.inv_mass[c.j]);
    const V3<Real>& n = g.k.normal;
    const Real vn = dot(n, g.v_rel);
    const V3<Real> vt = g.v_rel - vn * n;
    force = force + -2 * zeta * (std::sqrt(m_eff * c.kn) * vn * n + std::sqrt(m_eff * c.ks) * vt);
  }
  const V3<Real> arm = -cross(g.k.normal, force);
  const V3<Real> tj = g.a_j * arm, ti = g.a_i * arm;
  return {{g.k.normal.x, g.k.normal.y, g.k.normal.z, shear.x, shear.y, shear.z},
          {force.x, force.y, force.z, ti.x, ti.y, ti.z, tj.x, tj.y, tj.z},
          state};
}

TEST(ContactKernel, EveryWidthGivesTheBitsOfTheScalarLaw) {
  const Real dt = 1e-6, zeta = 0.05, mu = 0.4;
  const Real kn = pair_bond(Material{}).kn;
  for (bool viscous : {false, true}) {
    Rng rng(viscous ? 5 : 3);
    const Index count = 8 * 125 + 3;  // a last group shorter than every width
    const ContactBlock start = random_contacts(count, kn, mu, rng);
    for (int width : available_lane_widths()) {
      ContactBlock b = start;
      std::vector<Real> load(9 * count, -1);
      const ContactKernelArgs args = contact_kernel_args(b.s, b.pp, load.data(), dt, mu, zeta);
      // Two ranges, the first not a multiple of the width.
      contact_kernel(width, viscous)(args, 0, 5);
      contact_kernel(width, viscous)(args, 5, count);
      int seen[3] = {0, 0, 0};
      for (Index k = 0; k < count; ++k) {
        const ScalarContact r = scalar_contact(start, start.s.contacts[k], dt, mu, zeta, viscous);
        ++seen[r.state];
        const Contact& c = b.s.contacts[k];
        const Real history[6] = {c.normal.x(), c.normal.y(), c.normal.z(),
                                 c.shear.x(),  c.shear.y(),  c.shear.z()};
        for (int q = 0; q < 6; ++q)
          ASSERT_TRUE(same_bits(history[q], r.history[q]))
              << "width " << width << " contact " << k << " history " << q;
        for (int q = 0; q < 9; ++q)
          ASSERT_TRUE(same_bits(load[9 * k + q], r.load[q]))
              << "width " << width << " contact " << k << " load " << q;
      }
      // Every path was taken.
      EXPECT_GT(seen[0], 100) << viscous;
      EXPECT_GT(seen[1], 100) << viscous;
      EXPECT_GT(seen[2], 100) << viscous;
    }
  }
}

// A small compression test to the end (softening, breaks, contacts), once per width: the same
// peak, steps, breaks and curve to the last bit.
TEST(BondKernel, ASimulationDoesNotDependOnTheLaneWidth) {
  CompressionScene scene;
  scene.diameter = 0.040;
  RunOptions opt;
  opt.curve_every = 1;
  std::vector<Result> results;
  const std::vector<int> widths = available_lane_widths();
  for (int width : widths) {
    ASSERT_EQ(setenv("ICEDEM_LANES", std::to_string(width).c_str(), 1), 0);
    EXPECT_EQ(default_lane_width(), width);
    results.push_back(simulate(scene, Material{}, opt));
  }
  unsetenv("ICEDEM_LANES");
  EXPECT_EQ(default_lane_width(), widths.back());
  const Result& a = results.front();
  ASSERT_EQ(a.status, Status::Ok) << a.message;
  EXPECT_GT(a.broken_tension + a.broken_shear, 10);
  for (size_t w = 1; w < results.size(); ++w) {
    const Result& b = results[w];
    EXPECT_TRUE(same_bits(a.peak_stress, b.peak_stress)) << widths[w];
    EXPECT_EQ(a.steps, b.steps) << widths[w];
    EXPECT_EQ(a.broken_tension, b.broken_tension) << widths[w];
    EXPECT_EQ(a.broken_shear, b.broken_shear) << widths[w];
    ASSERT_EQ(a.curve.force.size(), b.curve.force.size());
    for (size_t k = 0; k < a.curve.force.size(); ++k)
      ASSERT_TRUE(same_bits(a.curve.force[k], b.curve.force[k])) << widths[w] << " step " << k;
  }
  std::printf(
      "[measure] D = 40 mm compression at widths 2..%d: %.9f MPa, %lld steps, %d + %d breaks\n",
      widths.back(), a.peak_stress / 1e6, static_cast<long long>(a.steps), a.broken_tension,
      a.broken_shear);
}

TEST(BondKernel, AnUnknownOrUnavailableWidthIsAClearError) {
  for (const char* bad : {"3", "16", "avx", "8x"}) {
    ASSERT_EQ(setenv("ICEDEM_LANES", bad, 1), 0);
    try {
      default_lane_width();
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("ICEDEM_LANES"), std::string::npos) << what;
      EXPECT_NE(what.find("allowed on this CPU: 2"), std::string::npos) << what;
    }
  }
  unsetenv("ICEDEM_LANES");
  EXPECT_THROW(bond_kernel(3, false), std::invalid_argument);
  EXPECT_THROW(contact_kernel(3, false), std::invalid_argument);
}

}  // namespace
