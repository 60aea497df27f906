#include "dem/random_packing.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <compare>
#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "dem/cell_grid.h"
#include "dem/random.h"
#include "dem/scalar.h"

namespace dem {

namespace {

// Relaxation: the spheres are quenched by FIRE (Bitzek et al. 2006, Phys. Rev. Lett. 97, 170201)
// on the harmonic overlap energy of pairs and faces, the O'Hern et al. (2003, Phys. Rev. E 68,
// 011306) protocol for jammed packings: below the jamming density the overlaps vanish, above it
// they stay. Lengths in mean diameters, unit stiffness, masses proportional to volume.
constexpr Real kRelaxed = 1e-3;   // largest overlap that counts as relaxed [mean diameters]
constexpr Real kBalanced = 1e-6;  // net force per sphere that counts as balanced [mean diameters]
constexpr int kMaxIterations = 20000;
constexpr int kStall = 1000;
// A quench that goes on is reported every kTick iterations (pack_random's hook): a trial of a
// large box (37,000 spheres) runs for minutes on a loaded machine.
constexpr int kTick = 10;
// A sphere this close to a loaded face (fraction of its diameter; the bonds' gap tolerance) is on
// it, and is moved onto it exactly (seat_loaded_faces).
constexpr Real kOnFace = 0.01;
// The draws above the bisection's that are tried too (pack_random): kProbes of them, up to kProbe.
constexpr int kProbes = 4;
constexpr Real kProbe = 0.01;

void check(const RandomPackingSpec& s) {
  auto bad = [](const std::string& field, const std::string& why) {
    throw std::invalid_argument("random packing: " + field + " " + why);
  };
  for (int a = 0; a < 3; ++a)
    if (!(s.box[a] > 0) || !std::isfinite(s.box[a])) bad("box", "must be positive and finite");
  if (!(s.d_min > 0) || !std::isfinite(s.d_min)) bad("d_min", "must be positive and finite");
  if (!(s.d_max >= s.d_min) || !std::isfinite(s.d_max)) bad("d_max", "must be finite and >= d_min");
  if (s.d_max > s.box.minCoeff()) bad("d_max", "must fit the box's smallest side");
  if (!(s.fraction_tolerance >= 1e-4 && s.fraction_tolerance <= 0.05))
    bad("fraction_tolerance", "must be in [1e-4, 0.05]");
  if (!(s.lognormal_sigma > 0 && s.lognormal_sigma <= 2))
    bad("lognormal_sigma", "must be in (0, 2]");
  if (!(std::abs(s.top_tilt) < 0.1)) bad("top_tilt", "must be below 0.1 rad");
}

Real draw_diameter(const RandomPackingSpec& s, Rng& rng) {
  switch (s.distribution) {
    case SizeDistribution::Monodisperse:
      return s.d_min;
    case SizeDistribution::Uniform:
      return s.d_min + (s.d_max - s.d_min) * rng.uniform();
    case SizeDistribution::Lognormal: {
      // Median sqrt(d_min d_max); redrawn (Box-Muller) until inside [d_min, d_max].
      const Real median = std::sqrt(s.d_min * s.d_max);
      for (int k = 0; k < 1000; ++k) {
        const Real g =
            std::sqrt(-2 * std::log(rng.uniform_open())) * std::cos(2 * kPi * rng.uniform());
        const Real d = median * std::exp(s.lognormal_sigma * g);
        if (d >= s.d_min && d <= s.d_max) return d;
      }
      return median;
    }
  }
  return s.d_min;
}

// Spheres drawn until their volume reaches `fraction` of the box; each centre uniform in the
// part of the box its sphere fits. One draw order, so a smaller fraction gives a prefix of the
// same spheres.
void draw_spheres(const RandomPackingSpec& s, Real fraction, RandomPacking& p) {
  Rng rng(s.seed * 0x9e3779b97f4a7c15ull + 0x2545f4914f6cdd1dull);
  const Real target = fraction * s.box.prod();
  Real volume = 0;
  p.x.clear();
  p.radius.clear();
  while (volume < target) {
    const Real d = draw_diameter(s, rng);
    Vec3 c;
    for (int a = 0; a < 3; ++a) c[a] = d / 2 + (s.box[a] - d) * rng.uniform();
    p.x.push_back(c);
    p.radius.push_back(d / 2);
    volume += kPi * d * d * d / 6;
  }
}

// Pairs within reach plus a skin, remade once a sphere has moved half the skin.
struct PairList {
  std::vector<BondPair> pairs;
  std::vector<Vec3> x_at_build;
  Real skin = 0;

  void update(const std::vector<Vec3>& x, const std::vector<Real>& r, Real rmax) {
    if (!x_at_build.empty()) {
      Real moved2 = 0;
      for (size_t i = 0; i < x.size(); ++i)
        moved2 = std::max(moved2, (x[i] - x_at_build[i]).squaredNorm());
      if (moved2 < 0.25 * skin * skin) return;
    }
    x_at_build = x;
    pairs.clear();
    CellGrid grid(x, 2 * rmax + skin);
    for (Index i = 0; i < static_cast<Index>(x.size()); ++i)
      grid.for_each_near(x[i], [&](Index j) {
        const Real reach = r[i] + r[j] + skin;
        if (j > i && (x[j] - x[i]).squaredNorm() < reach * reach) pairs.push_back({i, j});
      });
    std::sort(pairs.begin(), pairs.end(), [](const BondPair& a, const BondPair& b) {
      return a.i != b.i ? a.i < b.i : a.j < b.j;
    });
  }
};

// The box's faces: five axis planes and the top, z = box.z at x = box.x / 2, tilted by `tilt`.
struct Faces {
  Vec3 box;
  bool tilted;
  Vec3 top_normal;  // unit, into the box
  explicit Faces(const Vec3& b, Real tilt = 0)
      : box(b), tilted(tilt != 0), top_normal(std::sin(tilt), 0, -std::cos(tilt)) {}
  // Overlap of sphere (c, r) with the top face [m] (> 0: it crosses).
  Real top_overlap(const Vec3& c, Real r) const {
    return r - top_normal.dot(c - Vec3(box.x() / 2, 0, box.z()));
  }
};

// Overlap forces (unit stiffness) of pairs and box faces; returns the largest overlap [m].
Real overlap_forces(const Faces& faces, const std::vector<Vec3>& x, const std::vector<Real>& r,
                    const PairList& list, std::vector<Vec3>& f) {
  const Vec3& box = faces.box;
  std::fill(f.begin(), f.end(), Vec3::Zero());
  Real worst = 0;
  for (const BondPair& pr : list.pairs) {
    const Vec3 d = x[pr.j] - x[pr.i];
    const Real reach = r[pr.i] + r[pr.j];
    const Real d2 = d.squaredNorm();
    if (d2 >= reach * reach) continue;
    const Real dist = std::sqrt(d2);
    const Vec3 normal = dist > 0 ? Vec3(d / dist) : Vec3::UnitZ();
    const Real overlap = reach - dist;
    worst = std::max(worst, overlap);
    f[pr.i] -= overlap * normal;
    f[pr.j] += overlap * normal;
  }
  for (size_t i = 0; i < x.size(); ++i) {
    for (int a = 0; a < 3; ++a) {  // the box faces are rigid planes
      const Real low = r[i] - x[i][a], high = x[i][a] + r[i] - box[a];
      if (low > 0) f[i][a] += low, worst = std::max(worst, low);
      if (high > 0 && (a < 2 || !faces.tilted)) f[i][a] -= high, worst = std::max(worst, high);
    }
    const Real top = faces.tilted ? faces.top_overlap(x[i], r[i]) : 0;
    if (top > 0) f[i] += top * faces.top_normal, worst = std::max(worst, top);
  }
  return worst;
}

// Called with the iterations so far every kTick iterations of a quench that goes on (or empty).
using QuenchTick = std::function<void(int)>;

// FIRE to an energy minimum: true when the overlaps vanish there (below kRelaxed mean
// diameters), false when they stay (jammed) or the iterations run out.
bool quench(const Faces& box, RandomPacking& p, Real mean_d, const QuenchTick& tick) {
  const Index n = static_cast<Index>(p.x.size());
  const Real rmax = *std::max_element(p.radius.begin(), p.radius.end());
  std::vector<Vec3> v(n, Vec3::Zero()), f(n);
  std::vector<Real> inv_m(n);
  for (Index i = 0; i < n; ++i) inv_m[i] = std::pow(mean_d / (2 * p.radius[i]), 3);
  PairList list;
  list.skin = 0.2 * mean_d;
  // Unit stiffness per metre of overlap, unit mass for a mean sphere: periods of about 2 pi.
  const Real dt_max = 0.2, alpha0 = 0.1;
  Real dt = 0.05, alpha = alpha0;
  int since_reset = 0;
  list.update(p.x, p.radius, rmax);
  Real worst = overlap_forces(box, p.x, p.radius, list, f);
  Real worst_before = worst;
  for (p.iterations = 0; p.iterations < kMaxIterations; ++p.iterations) {
    if (worst < kRelaxed * mean_d) return true;
    // Jammed: over the last kStall iterations the largest overlap shrank by under a tenth.
    if (p.iterations % kStall == 0 && p.iterations > 0) {
      if (worst > 0.9 * worst_before) return false;
      worst_before = worst;
    }
    if (tick && p.iterations % kTick == 0 && p.iterations > 0) tick(p.iterations);
    Real power = 0, vv = 0, ff = 0, fmax2 = 0;
    for (Index i = 0; i < n; ++i) {
      power += f[i].dot(v[i]);
      vv += v[i].squaredNorm();
      ff += f[i].squaredNorm();
      fmax2 = std::max(fmax2, f[i].squaredNorm());
    }
    // At a minimum the forces balance while the overlaps stay: jammed.
    if (fmax2 < kBalanced * kBalanced * mean_d * mean_d) return false;
    if (power > 0) {
      const Real mix = ff > 0 ? std::sqrt(vv / ff) : 0;
      for (Index i = 0; i < n; ++i) v[i] = (1 - alpha) * v[i] + alpha * mix * f[i];
      if (++since_reset > 5) dt = std::min(dt * 1.1, dt_max), alpha *= 0.99;
    } else {
      for (Vec3& vi : v) vi.setZero();
      dt *= 0.5;
      alpha = alpha0;
      since_reset = 0;
    }
    for (Index i = 0; i < n; ++i) {  // semi-implicit Euler, as FIRE's MD step
      v[i] += dt * inv_m[i] * f[i];
      p.x[i] += dt * v[i];
    }
    list.update(p.x, p.radius, rmax);
    worst = overlap_forces(box, p.x, p.radius, list, f);
  }
  return false;
}

Real mean_diameter(const std::vector<Real>& radius) {
  Real d = 0;
  for (Real r : radius) d += 2 * r;
  return d / static_cast<Real>(radius.size());
}

Real largest_overlap(const Faces& box, const std::vector<Vec3>& x, const std::vector<Real>& r) {
  std::vector<Vec3> f(x.size());
  PairList list;
  list.update(x, r, *std::max_element(r.begin(), r.end()));
  return overlap_forces(box, x, r, list, f);
}

// The loaded faces (z = 0 and the top) made flat as a lab sample's ends are faced: every sphere
// on one (gap or overlap below kOnFace of its diameter) is moved along the face's normal to
// touch it. The quench leaves them up to 1e-3 mean diameters off, several times the failure
// stretch of a stiff bond (sigma_n^b / E of D), and a tool would then meet them one at a time.
void seat_loaded_faces(const Faces& faces, RandomPacking& p) {
  for (size_t i = 0; i < p.x.size(); ++i) {
    const Real r = p.radius[i], reach = kOnFace * 2 * r;
    if (std::abs(p.x[i].z() - r) < reach) p.x[i].z() = r;
    const Real top = faces.top_overlap(p.x[i], r);
    if (std::abs(top) < reach) p.x[i] += top * faces.top_normal;
  }
}

// quench_draw, with `tick` called as its quench goes on.
bool quench_draw_ticking(const RandomPackingSpec& spec, Real draw_fraction, RandomPacking& p,
                         const QuenchTick& tick) {
  check(spec);
  p = RandomPacking{};
  draw_spheres(spec, draw_fraction, p);
  const Faces faces(spec.box, spec.top_tilt);
  const bool relaxed = quench(faces, p, mean_diameter(p.radius), tick);
  p.max_overlap = largest_overlap(faces, p.x, p.radius) / mean_diameter(p.radius);
  return relaxed;
}

// The bisection's trials (pack_random): every one a fresh draw quenched from scratch, so the
// result depends on the seed alone; the densest that relaxes is kept. Each is reported to the
// hook as its quench goes on and as it ends; the hook only observes.
struct Trials {
  const RandomPackingSpec& spec;
  const PackingHook& hook;
  RandomPacking best, trial;
  int count = 0;
  long long iterations = 0;

  bool attempt(Real fraction, bool last = false) {
    const auto t0 = std::chrono::steady_clock::now();
    const int number = ++count;
    auto report = [&](int fire_iterations, TrialState state) {
      if (!hook) return;
      const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - t0;
      hook({.trial = number,
            .draw_fraction = fraction,
            .fire_iterations = fire_iterations,
            .state = state,
            .densest_relaxed = best.protocol.draw_fraction,
            .last = last,
            .trial_s = elapsed.count()});
    };
    // No hook, no tick: the quench then tests an empty function only.
    const QuenchTick tick = hook ? QuenchTick([&](int fire_iterations) {
      report(fire_iterations, TrialState::Quenching);
    })
                                 : QuenchTick{};
    const bool relaxed = quench_draw_ticking(spec, fraction, trial, tick);
    const int fire_iterations = trial.iterations;
    iterations += fire_iterations;
    if (relaxed && fraction > best.protocol.draw_fraction) {
      std::swap(best, trial);  // quench_draw_ticking starts the next trial afresh
      best.protocol.draw_fraction = fraction;
    }
    report(fire_iterations, relaxed ? TrialState::Relaxed : TrialState::Jammed);
    return relaxed;
  }
};

}  // namespace

bool quench_draw(const RandomPackingSpec& spec, Real draw_fraction, RandomPacking& p) {
  return quench_draw_ticking(spec, draw_fraction, p, {});
}

RandomPacking pack_random(const RandomPackingSpec& spec, const PackingHook& hook) {
  // The densest draw fraction whose quench relaxes, bisected (docs/model.md 5.5). The bracket's
  // top lies above any random packing's jamming point (0.64-0.66); its bottom relaxes unless the
  // box is only a few spheres wide, and then moves down.
  Real low = 0.50, high = 0.70;
  Trials t{spec, hook, {}, {}};
  while (!t.attempt(low)) {
    if (low < 0.15) throw std::invalid_argument("random packing: box too small to relax a draw");
    high = low;
    low -= 0.1;
  }
  while (high - low > spec.fraction_tolerance) {
    const Real mid = (low + high) / 2;
    (t.attempt(mid) ? low : high) = mid;
  }
  // Near the jamming point a fresh draw relaxes or jams by chance (a band of about 1 / sqrt(N)
  // in the fraction): the draws up to kProbe above the bisection's are tried too, and the
  // densest that relaxes is kept.
  for (int k = 1; k <= kProbes; ++k) t.attempt(low + k * kProbe / kProbes, k == kProbes);
  RandomPacking best = std::move(t.best);
  const Faces faces(spec.box, spec.top_tilt);
  seat_loaded_faces(faces, best);
  best.max_overlap = largest_overlap(faces, best.x, best.radius) / mean_diameter(best.radius);
  best.protocol.trials = t.count;
  best.protocol.fire_iterations = t.iterations;
  order_spatially(best, (spec.d_min + spec.d_max) / 2);
  return best;
}

void order_spatially(RandomPacking& p, Real cell) {
  struct Cell {
    std::int64_t z, y, x;
    auto operator<=>(const Cell&) const = default;
  };
  auto cell_of = [&](const Vec3& c) {
    auto k = [&](int a) { return static_cast<std::int64_t>(std::floor(c[a] / cell)); };
    return Cell{k(2), k(1), k(0)};
  };
  std::vector<Index> order(p.x.size());
  std::vector<Cell> key(p.x.size());
  for (size_t i = 0; i < p.x.size(); ++i) {
    order[i] = static_cast<Index>(i);
    key[i] = cell_of(p.x[i]);
  }
  std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) { return key[a] < key[b]; });
  std::vector<Vec3> x(order.size());
  std::vector<Real> radius(order.size());
  for (size_t n = 0; n < order.size(); ++n) {
    x[n] = p.x[order[n]];
    radius[n] = p.radius[order[n]];
  }
  p.x = std::move(x);
  p.radius = std::move(radius);
}

PackingStats packing_stats(const std::vector<Vec3>& x, const std::vector<Real>& radius,
                           const std::vector<BondPair>& bonds, Real box_volume) {
  PackingStats st;
  st.particles = static_cast<Index>(x.size());
  Real solid = 0;
  for (Real r : radius) solid += 4.0 / 3.0 * kPi * r * r * r;
  st.porosity = 1 - solid / box_volume;
  st.coordination =
      x.empty() ? 0 : 2.0 * static_cast<Real>(bonds.size()) / static_cast<Real>(x.size());
  if (bonds.empty()) return st;
  Eigen::Matrix3d fabric = Eigen::Matrix3d::Zero();
  for (const BondPair& b : bonds) {
    const Vec3 n = (x[b.j] - x[b.i]).normalized();
    fabric += n * n.transpose();
  }
  fabric /= static_cast<Real>(bonds.size());
  const Eigen::Matrix3d a = 7.5 * (fabric - Eigen::Matrix3d::Identity() / 3);
  st.fabric_anisotropy = std::sqrt(1.5 * (a.array() * a.array()).sum());
  return st;
}

Real interior_solid_fraction(const std::vector<Vec3>& x, const std::vector<Real>& radius,
                             const Vec3& box, Real margin) {
  const Vec3 inner = box - Vec3::Constant(2 * margin);
  if (inner.minCoeff() <= 0) return std::numeric_limits<Real>::quiet_NaN();
  Real solid = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const Vec3 c = x[i] - Vec3::Constant(margin);
    if ((c.array() >= 0).all() && (c.array() < inner.array()).all())
      solid += 4.0 / 3.0 * kPi * radius[i] * radius[i] * radius[i];
  }
  return solid / inner.prod();
}

std::vector<Real> coordination_by_wall_distance(const std::vector<Vec3>& x,
                                                const std::vector<BondPair>& bonds, const Vec3& box,
                                                Real bin, int bins) {
  std::vector<Real> count(bins, 0), total(bins, 0);
  std::vector<int> z(x.size(), 0);
  for (const BondPair& b : bonds) ++z[b.i], ++z[b.j];
  for (size_t i = 0; i < x.size(); ++i) {
    Real wall = std::numeric_limits<Real>::max();
    for (int a = 0; a < 3; ++a) wall = std::min({wall, x[i][a], box[a] - x[i][a]});
    const int k = static_cast<int>(std::max<Real>(0, wall) / bin);
    if (k >= bins) continue;
    count[k] += 1;
    total[k] += z[i];
  }
  for (int k = 0; k < bins; ++k) total[k] = count[k] > 0 ? total[k] / count[k] : 0;
  return total;
}

}  // namespace dem
