// Uniaxial compression (docs/model.md 5.1, the paper's Fig. 3): an HCP block between two plates,
// the loading axis along the stacking direction; sigma_c = P_max / (a1 a2) (Eq. 10), a1 x a2
// under the configured section rule.
#include <cmath>
#include <limits>

#include "dem/scenes/scene.h"

namespace dem {

namespace {
// The top platen, tilted by `tilt_deg` about the y axis through x = xc, as low as it can be
// without overlapping a sphere: it touches the highest one along its normal.
Plane top_platen(const std::vector<Vec3>& x, const std::vector<Real>& radius, Real xc,
                 Real tilt_deg, Real speed) {
  const Real a = tilt_deg * kPi / 180;
  const Vec3 normal(std::sin(a), 0, -std::cos(a));  // towards the particles
  // normal . (x_i - p) >= r_i for every sphere, with p = (xc, 0, z0).
  Real z0 = -std::numeric_limits<Real>::max();
  for (size_t i = 0; i < x.size(); ++i)
    z0 = std::max(z0, x[i].z() + (radius[i] + normal.x() * (xc - x[i].x())) / std::cos(a));
  return Plane{Vec3(xc, 0, z0), normal, Vec3(0, 0, -speed)};
}

// Confined compression (docs/model.md 5.8): four frictionless side plates touching the
// outermost spheres (a lubricated cell: no side friction carries axial load), at rest until the
// servo (dem/servo.h) drives them. Each loads the tributary face it closes: the other side of
// the section times the tributary height, n layers x their spacing for a lattice (gauge x n / (n
// - 1)), the plate distance for a random packing.
void add_side_walls(const CompressionScene& c, const Vec3& surface_lo, const Vec3& surface_hi,
                    bool random, SceneSetup& s) {
  s.confinement = c.confinement;
  s.confining_pressure = c.confining_pressure;
  s.confinement_ratio = c.confinement_ratio;
  s.servo_relaxation = c.servo_relaxation;
  const Real layers = s.counts[2];
  const Real height = random || layers < 2 ? surface_hi.z() - surface_lo.z()
                                           : s.gauge_length * layers / (layers - 1);
  for (int axis = 0; axis < 2; ++axis) {
    const Real face = (axis == 0 ? s.section_height : s.section_width) * height;
    for (const Real side : {-1.0, 1.0}) {
      Vec3 point = Vec3::Zero(), normal = Vec3::Zero();
      point[axis] = side < 0 ? surface_lo[axis] : surface_hi[axis];
      normal[axis] = -side;  // towards the particles
      s.side_walls.push_back(static_cast<Index>(s.tools.size()));
      s.side_wall_area.push_back(face);
      s.tools.push_back(Plane{point, normal, Vec3::Zero(), true});
    }
  }
}
}  // namespace

SceneSetup setup_compression(const CompressionScene& c, const Imperfection& imp,
                             const PackingHook& packing) {
  SceneSetup s;
  s.name = "compression";
  s.diameter = c.diameter;
  const Real r = c.diameter / 2;
  // Lattice axes (row, rows, layers) = (x, y, z): layers stack along the loading axis z.
  const bool random = c.lattice == Lattice::Random;
  if (random) {
    // Packed against the platens as they stand: a tilted top platen is seated too.
    place_random_packing(s, Vec3(c.a1, c.a2, c.height), c.diameter, c.size_ratio,
                         c.size_distribution, imp.seed, c.platen_tilt_deg * kPi / 180, packing);
  } else {
    s.counts = counts_for_box(c.lattice, c.diameter, {c.a1, c.a2, c.height});
    s.x = lattice_positions(c.lattice, c.diameter, s.counts);
    s.radius.assign(s.x.size(), r);
  }
  jitter_positions(s.x, c.diameter, imp);
  // Centre extents, and the spheres' own (lower and upper surfaces).
  Vec3 lo = s.x[0], hi = s.x[0], surface_lo = s.x[0], surface_hi = s.x[0];
  for (size_t i = 0; i < s.x.size(); ++i) {
    lo = lo.cwiseMin(s.x[i]);
    hi = hi.cwiseMax(s.x[i]);
    surface_lo = surface_lo.cwiseMin(s.x[i] - Vec3::Constant(s.radius[i]));
    surface_hi = surface_hi.cwiseMax(s.x[i] + Vec3::Constant(s.radius[i]));
  }
  // Plates touch the outermost spheres with zero gap: no seating phase to simulate. A random
  // packing was packed against these planes, so its faces are seated.
  s.tools.push_back(Plane{Vec3(0, 0, surface_lo.z()), Vec3::UnitZ(), Vec3::Zero()});
  s.tools.push_back(
      top_platen(s.x, s.radius, 0.5 * (lo.x() + hi.x()), c.platen_tilt_deg, c.loading_speed));
  s.loading_tool = 1;
  s.load_direction = Vec3::UnitZ();  // the particles push the top plate up
  // Eq. 10's a1 x a2 under the section rule (docs/model.md 5.6). A zero nominal size (a one-row
  // sample) falls back to one diameter. Lattice rows run along x (D apart) and stack along y
  // (sqrt(3)/2 D apart); a random packing fills the nominal box, which is what it represents.
  const SectionSides nominal{c.a1 > 0 ? c.a1 : c.diameter, c.a2 > 0 ? c.a2 : c.diameter};
  const SectionChoices sections{
      nominal,
      {surface_hi.x() - surface_lo.x(), surface_hi.y() - surface_lo.y()},
      random
          ? nominal
          : SectionSides{s.counts[0] * c.diameter, s.counts[1] * c.diameter * std::sqrt(3.0) / 2}};
  s.section = c.section;
  s.section_width = sections.pick(c.section).width;
  s.section_height = sections.pick(c.section).height;
  // The strain gauge: a lattice's centre-to-centre height H1 (docs/model.md 5.1), a random
  // packing's plate distance.
  const Real gauge = random ? surface_hi.z() - surface_lo.z() : hi.z() - lo.z();
  s.gauge_length = gauge > 0 ? gauge : c.diameter;
  s.box_volume = c.a1 * c.a2 * c.height;
  s.stress_per_force = 1 / (s.section_width * s.section_height);
  s.strain_per_displacement = 1 / s.gauge_length;
  s.modulus_per_stiffness = s.gauge_length / (s.section_width * s.section_height);
  s.default_max_displacement = 0.02 * s.gauge_length;
  s.loading_speed = c.loading_speed;
  s.approach_speed = c.approach_speed;
  s.loading_protocol = c.loading_protocol;
  s.unbalanced_ratio = c.unbalanced_ratio;
  s.rate_per_period = c.rate_per_period;
  s.taper_from_utilization = c.taper_from_utilization;
  s.taper_to_utilization = c.taper_to_utilization;
  if (c.confinement != Confinement::None) add_side_walls(c, surface_lo, surface_hi, random, s);
  return s;
}

}  // namespace dem
