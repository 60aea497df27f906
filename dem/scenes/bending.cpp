// Three-point bending (SPEC 5.2, the paper's Fig. 4): an HCP beam on two support cylinders, a
// loading cylinder at mid-span; sigma_f = 3/2 P_max S / (b1 h1^2) (Eq. 11).
#include <cmath>
#include <limits>
#include <string>

#include "dem/scenes/scene.h"

namespace dem {

namespace {
// Height of a horizontal cylinder axis (along y) at x = xc that just touches the lowest
// (below = true) or highest sphere within reach, with no overlap anywhere.
Real touching_axis_height(const std::vector<Vec3>& x, Real r, Real rc, Real xc, bool below) {
  Real best = below ? std::numeric_limits<Real>::max() : std::numeric_limits<Real>::lowest();
  const Real reach = rc + r;
  for (const Vec3& p : x) {
    const Real dx = p.x() - xc;
    if (std::abs(dx) >= reach) continue;
    const Real dz = std::sqrt(reach * reach - dx * dx);
    best = below ? std::min(best, p.z() - dz) : std::max(best, p.z() + dz);
  }
  return best;
}
}  // namespace

SceneSetup setup_bending(const BendingScene& b, const Imperfection& imp) {
  SceneSetup s;
  s.name = "bending";
  s.diameter = b.diameter;
  const Real r = b.diameter / 2;
  // Lattice axes (row, rows, layers): rows run along the beam (x). Layers stack across the
  // width (y) or vertically (z).
  const bool layers_across_width = b.stacking == BendingStacking::Width;
  const std::array<Real, 3> box = layers_across_width ? std::array<Real, 3>{b.length, b.height, b.width}
                                                      : std::array<Real, 3>{b.length, b.width, b.height};
  s.counts = counts_for_box(b.lattice, b.diameter, box);
  std::vector<Vec3> lat = lattice_positions(b.lattice, b.diameter, s.counts);
  s.x.reserve(lat.size());
  for (const Vec3& p : lat)
    s.x.push_back(layers_across_width ? Vec3(p.x(), p.z(), p.y()) : Vec3(p.x(), p.y(), p.z()));
  jitter_positions(s.x, b.diameter, imp);
  s.radius.assign(s.x.size(), r);

  // Mid-span is the lattice's centroid along the beam, so the supports and the nose sit
  // symmetrically with respect to the particles and the beam is not pushed along its length.
  Real xc = 0;
  Vec3 lo = s.x[0], hi = s.x[0];
  for (const Vec3& p : s.x) {
    xc += p.x();
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  xc /= static_cast<Real>(s.x.size());
  const Vec3 axis = Vec3::UnitY();
  if (b.span / 2 > std::min(xc - lo.x(), hi.x() - xc))
    throw ParameterError("span", b.span,  // the lattice length, to the micrometre
                         open_closed(0, std::round((hi.x() - lo.x()) * 1e6) / 1e6).in("m").because("the lattice length"));
  for (Real side : {-1.0, 1.0}) {
    const Real xs = xc + side * b.span / 2;
    s.tools.push_back(Cylinder{Vec3(xs, 0, touching_axis_height(s.x, r, b.support_radius, xs, true)),
                               axis, b.support_radius, Vec3::Zero()});
  }
  s.tools.push_back(Cylinder{Vec3(xc, 0, touching_axis_height(s.x, r, b.nose_radius, xc, false)),
                             axis, b.nose_radius, Vec3(0, 0, -b.loading_speed)});
  s.loading_tool = 2;
  s.load_direction = Vec3::UnitZ();

  // The section that enters Eq. 11 (SPEC 5.2: an open question answered by measurement).
  const int n_width = layers_across_width ? s.counts[2] : s.counts[1];
  const int n_height = layers_across_width ? s.counts[1] : s.counts[2];
  const Real pitch_width = b.diameter * (layers_across_width ? std::sqrt(2.0 / 3) : std::sqrt(3.0) / 2);
  const Real pitch_height = b.diameter * (layers_across_width ? std::sqrt(3.0) / 2 : std::sqrt(2.0 / 3));
  switch (b.section) {
    case BendingSection::Nominal:
      s.section_width = b.width;
      s.section_height = b.height;
      break;
    case BendingSection::Envelope:  // the spheres' bounding box
      s.section_width = hi.y() - lo.y() + b.diameter;
      s.section_height = hi.z() - lo.z() + b.diameter;
      break;
    case BendingSection::Tributary:  // what n layers / rows of the lattice represent
      s.section_width = n_width * pitch_width;
      s.section_height = n_height * pitch_height;
      break;
  }
  if (s.section_width <= 0) s.section_width = b.diameter;
  s.span = b.span;
  s.stress_per_force = 1.5 * b.span / (s.section_width * s.section_height * s.section_height);
  s.strain_per_displacement = 0;
  // Flexural modulus from the initial slope: E = S^3 / (4 b h^3) dP/d(delta).
  s.modulus_per_stiffness =
      std::pow(b.span, 3) / (4 * s.section_width * std::pow(s.section_height, 3));
  s.default_max_displacement = 0.02 * b.span;
  s.loading_speed = b.loading_speed;
  s.approach_speed = b.approach_speed;
  return s;
}

}  // namespace dem
