// The bond and integration kernels (dem/bond_kernel.h, dem/integrate_kernel.h) at every lane
// width this CPU runs (2 SSE2, 4 AVX2, 8 AVX-512F) must give bit for bit what the scalar code
// gives pair by pair and particle by particle, in every state (bonds elastic, softening, breaking
// in tension and in shear, with and without viscous damping; particles with and without local
// damping, moving either way or at rest), and a whole simulation must not depend on the width.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "dem/bond_kernel.h"
#include "dem/bond_law.h"
#include "dem/integrate_kernel.h"
#include "dem/model.h"
#include "dem/pair_kinematics.h"
#include "dem/random.h"
#include "dem/simulate.h"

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

// The leapfrog step of one particle with Eigen vectors, as a plain loop writes it: Cundall local
// damping against the velocity at time t, then v, x and w; the terms of the kinetic energy
// (twice), the squared speed and the damping work.
struct ScalarParticle {
  Vec3 x, v, w;
  Real kinetic, speed2, damped;
};
ScalarParticle scalar_particle(Vec3 x, Vec3 v, Vec3 w, Vec3 f, Vec3 t, Real inv_mass,
                               Real inv_inertia, Real mass, Real radius, Real dt, Real alpha,
                               bool local) {
  Vec3 fd = Vec3::Zero(), td = Vec3::Zero();
  if (local) {
    const Vec3 v_now = v + 0.5 * dt * inv_mass * f;
    const Vec3 w_now = w + 0.5 * dt * inv_inertia * t;
    for (int a = 0; a < 3; ++a) {
      fd[a] = alpha * std::abs(f[a]) * ((v_now[a] > 0) - (v_now[a] < 0));
      td[a] = alpha * std::abs(t[a]) * ((w_now[a] > 0) - (w_now[a] < 0));
    }
    f -= fd;
    t -= td;
  }
  const Vec3 v_old = v, w_old = w;
  v += dt * inv_mass * f;
  x += dt * v;
  w += dt * inv_inertia * t;
  const Real v2 = v.squaredNorm(), w2 = w.squaredNorm();
  return {x,
          v,
          w,
          mass * v2 + w2 / inv_inertia,
          v2 + w2 * radius * radius,
          0.5 * dt * (fd.dot(v_old + v) + td.dot(w_old + w))};
}

TEST(IntegrateKernel, EveryWidthGivesTheBitsOfTheScalarStep) {
  const Real dt = 1e-6, alpha = 0.7;
  const Index n = 8 * 125 + 3;  // a last group shorter than every width
  Rng rng(13);
  std::vector<Real> x, v, w, f, t, inv_mass, inv_inertia, mass, radius;
  for (Index i = 0; i < n; ++i) {
    const Real r = 0.005 + 0.01 * rng.uniform(), m = 3e3 * r * r * r;
    radius.push_back(r);
    mass.push_back(m);
    inv_mass.push_back(1 / m);
    inv_inertia.push_back(1 / (0.4 * m * r * r));
    for (int c = 0; c < 3; ++c) {
      // Some components at rest and unloaded (no damping direction), and forces large enough
      // to reverse the velocity within the step, so that every sign of the damping is taken.
      const bool rest = rng.uniform() < 0.1;
      x.push_back(rng.symmetric());
      v.push_back(rest ? 0 : 0.01 * rng.symmetric());
      w.push_back(rest ? 0 : rng.symmetric());
      f.push_back(rest ? 0 : 0.02 * m / dt * rng.symmetric());
      t.push_back(rest ? 0 : 2 / (inv_inertia.back() * dt) * rng.symmetric());
    }
  }
  const auto at = [](const std::vector<Real>& a, Index i) {
    return Vec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
  };
  for (bool local : {false, true})
    for (int width : available_lane_widths()) {
      std::vector<Real> xk = x, vk = v, wk = w;
      const IntegrateKernelArgs args{
          xk.data(),          vk.data(),   wk.data(),     f.data(), t.data(), inv_mass.data(),
          inv_inertia.data(), mass.data(), radius.data(), dt,       alpha};
      // Two ranges, the first not a multiple of the width; each sums its own particles.
      const IntegrateSums first = integrate_kernel(width, local)(args, 0, 5);
      const IntegrateSums second = integrate_kernel(width, local)(args, 5, n);
      Real kinetic[2] = {0, 0}, speed2[2] = {0, 0}, damped[2] = {0, 0};
      for (Index i = 0; i < n; ++i) {
        const ScalarParticle p =
            scalar_particle(at(x, i), at(v, i), at(w, i), at(f, i), at(t, i), inv_mass[i],
                            inv_inertia[i], mass[i], radius[i], dt, alpha, local);
        for (int c = 0; c < 3; ++c) {
          ASSERT_TRUE(same_bits(xk[3 * i + c], p.x[c])) << width << " " << local << " x " << i;
          ASSERT_TRUE(same_bits(vk[3 * i + c], p.v[c])) << width << " " << local << " v " << i;
          ASSERT_TRUE(same_bits(wk[3 * i + c], p.w[c])) << width << " " << local << " w " << i;
        }
        const int range = i < 5 ? 0 : 1;
        kinetic[range] += p.kinetic;
        speed2[range] = std::max(speed2[range], p.speed2);
        damped[range] += p.damped;
      }
      int part = 0;
      for (const IntegrateSums& s : {first, second}) {
        EXPECT_TRUE(same_bits(s.kinetic, kinetic[part])) << width << " " << local;
        EXPECT_TRUE(same_bits(s.speed2, speed2[part])) << width << " " << local;
        EXPECT_TRUE(same_bits(s.damped, damped[part])) << width << " " << local;
        ++part;
      }
      if (local) {
        EXPECT_GT(damped[1], 0);  // damping took work out
      }
    }
}

// A small compression test to the end (softening, breaks, contacts), once per width, with local
// and with viscous damping: the same peak, steps, breaks and curve to the last bit.
TEST(BondKernel, ASimulationDoesNotDependOnTheLaneWidth) {
  CompressionScene scene;
  scene.diameter = 0.040;
  const std::vector<int> widths = available_lane_widths();
  for (Damping damping : {Damping::Local, Damping::Viscous}) {
    RunOptions opt;
    opt.curve_every = 1;
    opt.damping = damping;
    std::vector<Result> results;
    for (int width : widths) {
      ASSERT_EQ(setenv("ICEDEM_LANES", std::to_string(width).c_str(), 1), 0);
      EXPECT_EQ(default_lane_width(), width);
      results.push_back(simulate(scene, Material{}, opt));
    }
    unsetenv("ICEDEM_LANES");
    EXPECT_EQ(default_lane_width(), widths.back());
    const Result& a = results.front();
    const int local = damping == Damping::Local;
    ASSERT_EQ(a.status, Status::Ok) << a.message;
    EXPECT_GT(a.broken_tension + a.broken_shear, 10) << local;
    for (size_t w = 1; w < results.size(); ++w) {
      const Result& b = results[w];
      EXPECT_TRUE(same_bits(a.peak_stress, b.peak_stress)) << widths[w] << " " << local;
      EXPECT_EQ(a.steps, b.steps) << widths[w] << " " << local;
      EXPECT_EQ(a.broken_tension, b.broken_tension) << widths[w] << " " << local;
      EXPECT_EQ(a.broken_shear, b.broken_shear) << widths[w] << " " << local;
      ASSERT_EQ(a.curve.force.size(), b.curve.force.size());
      for (size_t k = 0; k < a.curve.force.size(); ++k)
        ASSERT_TRUE(same_bits(a.curve.force[k], b.curve.force[k]))
            << widths[w] << " " << local << " step " << k;
    }
    std::printf(
        "[measure] D = 40 mm compression, %s damping, at widths 2..%d: %.9f MPa, %lld steps, %d + "
        "%d breaks\n",
        local ? "local" : "viscous", widths.back(), a.peak_stress / 1e6,
        static_cast<long long>(a.steps), a.broken_tension, a.broken_shear);
  }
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
  EXPECT_THROW(integrate_kernel(3, false), std::invalid_argument);
}

}  // namespace
