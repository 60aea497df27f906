// Three-point bending (docs/model.md 5.2, the paper's Fig. 4): an HCP beam on two support
// cylinders, a loading cylinder at mid-span; sigma_f = 3/2 P_max S / (b1 h1^2) (Eq. 11).
#include <cmath>
#include <limits>
#include <string>

#include "dem/scenes/scene.h"

namespace dem {

namespace {
// Height of a horizontal cylinder axis (along y) at x = xc that just touches the lowest
// (below = true) or highest sphere within reach, with no overlap anywhere.
Real touching_axis_height(const std::vector<Vec3>& x, const std::vector<Real>& radius, Real rc,
                          Real xc, bool below) {
  Real best = below ? std::numeric_limits<Real>::max() : std::numeric_limits<Real>::lowest();
  for (size_t i = 0; i < x.size(); ++i) {
    const Real reach = rc + radius[i];
    const Real dx = x[i].x() - xc;
    if (std::abs(dx) >= reach) continue;
    const Real dz = std::sqrt(reach * reach - dx * dx);
    best = below ? std::min(best, x[i].z() - dz) : std::max(best, x[i].z() + dz);
  }
  return best;
}

// Every multiple of D/2 along the rows is a mirror plane of the infinite lattice (rows are
// offset by 0, D/2 or D). Keeps the spheres whose mirror image about the plane x = c is in the
// sample, for the c that keeps the most (the one nearest the sample's middle on a tie), and
// returns c. `lat` is in lattice axes, rows of n_row spheres in ascending x (lattice_positions).
Real make_mirror_symmetric(std::vector<Vec3>& lat, int n_row, Real d) {
  const auto half_steps = [d](Real x) { return std::lround(2 * x / d); };
  long h_lo = half_steps(lat.front().x()), h_hi = h_lo;
  for (const Vec3& p : lat) {
    h_lo = std::min(h_lo, half_steps(p.x()));
    h_hi = std::max(h_hi, half_steps(p.x()));
  }
  // Mirror about c = C D/2 maps half-step h to 2C - h; a row [first, last] keeps the h with
  // 2C - h in [first, last].
  const auto kept = [&](long c2, std::vector<Vec3>* out) {
    size_t n = 0;
    for (size_t row = 0; row < lat.size(); row += n_row) {
      const long first = half_steps(lat[row].x()), last = half_steps(lat[row + n_row - 1].x());
      for (size_t i = row; i < row + n_row; ++i) {
        const long mirror = c2 - half_steps(lat[i].x());
        if (mirror < first || mirror > last) continue;
        ++n;
        if (out) out->push_back(lat[i]);
      }
    }
    return n;
  };
  long best = h_lo + h_hi;  // 2C at the middle; C itself must be a whole number of half-steps
  size_t best_kept = 0;
  for (long c = (h_lo + h_hi) / 2 - 1; c <= (h_lo + h_hi + 1) / 2 + 1; ++c) {
    const size_t n = kept(2 * c, nullptr);
    if (n > best_kept ||
        (n == best_kept && std::abs(2 * c - h_lo - h_hi) < std::abs(best - h_lo - h_hi))) {
      best = 2 * c;
      best_kept = n;
    }
  }
  std::vector<Vec3> symmetric;
  symmetric.reserve(best_kept);
  kept(best, &symmetric);
  lat = std::move(symmetric);
  return best * d / 4;
}

// Where the beam's sample lies along its length: the plane of the nose and the outermost
// centres [m].
struct BeamExtent {
  Real xc, x_lo, x_hi;
};

// The HCP or FCC beam, made mirror-symmetric about the plane of the nose before the jitter, so
// that the tools touch it symmetrically and do not push it along its length.
BeamExtent lattice_beam(const BendingScene& b, const Imperfection& imp, SceneSetup& s) {
  // Lattice axes (row, rows, layers): rows run along the beam (x). Layers stack across the
  // width (y) or vertically (z).
  const bool layers_across_width = b.stacking == BendingStacking::Width;
  const std::array<Real, 3> box = layers_across_width
                                      ? std::array<Real, 3>{b.length, b.height, b.width}
                                      : std::array<Real, 3>{b.length, b.width, b.height};
  s.counts = counts_for_box(b.lattice, b.diameter, box);
  std::vector<Vec3> lat = lattice_positions(b.lattice, b.diameter, s.counts);
  BeamExtent e{make_mirror_symmetric(lat, s.counts[0], b.diameter), 0, 0};
  e.x_lo = e.x_hi = e.xc;
  for (const Vec3& p : lat) {
    e.x_lo = std::min(e.x_lo, p.x());
    e.x_hi = std::max(e.x_hi, p.x());
  }
  s.x.reserve(lat.size());
  for (const Vec3& p : lat)
    s.x.push_back(layers_across_width ? Vec3(p.x(), p.z(), p.y()) : Vec3(p.x(), p.y(), p.z()));
  jitter_positions(s.x, b.diameter, imp);
  s.radius.assign(s.x.size(), b.diameter / 2);
  return e;
}

// A dense random packing of the beam's box (docs/model.md 5.5), packed against its faces; the
// nose at the middle of the box. No lattice: no mirror plane to find, no apex to round to.
BeamExtent random_beam(const BendingScene& b, const Imperfection& imp, const PackingHook& packing,
                       SceneSetup& s) {
  place_random_packing(s, Vec3(b.length, b.width, b.height), b.diameter, b.size_ratio,
                       b.size_distribution, imp.seed, 0, packing);
  jitter_positions(s.x, b.diameter, imp);
  BeamExtent e{b.length / 2, s.x[0].x(), s.x[0].x()};
  for (const Vec3& p : s.x) {
    e.x_lo = std::min(e.x_lo, p.x());
    e.x_hi = std::max(e.x_hi, p.x());
  }
  return e;
}

// The section sides of each rule (docs/model.md 5.6): a lattice's tributary section is its rows
// and layers times their spacing, a random packing's the box it fills.
SectionChoices beam_sections(const BendingScene& b, const SceneSetup& s) {
  Vec3 lo = s.x[0], hi = s.x[0];
  for (size_t i = 0; i < s.x.size(); ++i) {
    lo = lo.cwiseMin(s.x[i] - Vec3::Constant(s.radius[i]));
    hi = hi.cwiseMax(s.x[i] + Vec3::Constant(s.radius[i]));
  }
  const SectionSides nominal{b.width, b.height}, envelope{hi.y() - lo.y(), hi.z() - lo.z()};
  if (b.lattice == Lattice::Random) return {nominal, envelope, nominal};
  const bool layers_across_width = b.stacking == BendingStacking::Width;
  const int n_width = layers_across_width ? s.counts[2] : s.counts[1];
  const int n_height = layers_across_width ? s.counts[1] : s.counts[2];
  const Real pitch_width =
      b.diameter * (layers_across_width ? std::sqrt(2.0 / 3) : std::sqrt(3.0) / 2);
  const Real pitch_height =
      b.diameter * (layers_across_width ? std::sqrt(3.0) / 2 : std::sqrt(2.0 / 3));
  return {nominal, envelope, {n_width * pitch_width, n_height * pitch_height}};
}
}  // namespace

SceneSetup setup_bending(const BendingScene& b, const Imperfection& imp,
                         const PackingHook& packing) {
  SceneSetup s;
  s.name = "bending";
  s.diameter = b.diameter;
  const bool random = b.lattice == Lattice::Random;
  const BeamExtent e = random ? random_beam(b, imp, packing, s) : lattice_beam(b, imp, s);
  const Real xc = e.xc, x_lo = e.x_lo, x_hi = e.x_hi;

  // The supports sit on mirror planes of the lattice too (on a sphere's apex or midway between
  // two): the span is a whole number of diameters, the nearest to the one asked for that keeps
  // them D/2 inside the outermost centres (not under a lone corner sphere at a row's end). A
  // random packing has no such planes: its span is the one asked for.
  const Real half_length = (x_hi - x_lo) / 2;  // x_hi - xc = xc - x_lo
  if (b.span / 2 > half_length + b.diameter / 4)
    throw ParameterError("span", b.span,  // the lattice length, to the micrometre
                         open_closed(0, std::round((x_hi - x_lo) * 1e6) / 1e6)
                             .in("m")
                             .because("the lattice length"));
  const Real n_max = std::floor((2 * half_length - b.diameter) / b.diameter + 1e-9);
  const Real n_span = std::max<Real>(1, std::min(n_max, std::round(b.span / b.diameter)));
  s.span_requested = b.span;
  s.span = random ? b.span : n_span * b.diameter;
  const Vec3 axis = Vec3::UnitY();
  for (Real side : {-1.0, 1.0}) {
    const Real xs = xc + side * s.span / 2;
    Cylinder support{Vec3(xs, 0, touching_axis_height(s.x, s.radius, b.support_radius, xs, true)),
                     axis, b.support_radius, Vec3::Zero()};
    support.frictionless = b.supports == BendingSupports::Roller;
    s.tools.push_back(support);
  }
  s.tools.push_back(
      Cylinder{Vec3(xc, 0, touching_axis_height(s.x, s.radius, b.nose_radius, xc, false)), axis,
               b.nose_radius, Vec3(0, 0, -b.loading_speed)});
  s.loading_tool = 2;
  s.load_direction = Vec3::UnitZ();
  s.beam_axis = Vec3::UnitX();

  // Eq. 11's b1 x h1 under the section rule (docs/model.md 5.6).
  const SectionChoices sections = beam_sections(b, s);
  s.section = b.section;
  s.section_width = sections.pick(b.section).width;
  s.section_height = sections.pick(b.section).height;
  if (s.section_width <= 0) s.section_width = b.diameter;
  s.box_volume = b.length * b.width * b.height;
  s.stress_per_force = 1.5 * s.span / (s.section_width * s.section_height * s.section_height);
  s.strain_per_displacement = 0;
  // Flexural modulus from the initial slope: E = S^3 / (4 b h^3) dP/d(delta).
  s.modulus_per_stiffness =
      std::pow(s.span, 3) / (4 * s.section_width * std::pow(s.section_height, 3));
  s.default_max_displacement = 0.02 * s.span;
  s.loading_speed = b.loading_speed;
  s.approach_speed = b.approach_speed;
  s.loading_protocol = b.loading_protocol;
  s.unbalanced_ratio = b.unbalanced_ratio;
  s.rate_per_period = b.rate_per_period;
  s.taper_from_utilization = b.taper_from_utilization;
  s.taper_to_utilization = b.taper_to_utilization;
  return s;
}

}  // namespace dem
