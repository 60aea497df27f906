// Uniaxial compression (SPEC 5.1, the paper's Fig. 3): an HCP block between two plates, the
// loading axis along the stacking direction; sigma_c = P_max / (a1 a2) (Eq. 10), a1 x a2 under
// the configured section rule.
#include <cmath>

#include "dem/scenes/scene.h"

namespace dem {

SceneSetup setup_compression(const CompressionScene& c, const Imperfection& imp) {
  SceneSetup s;
  s.name = "compression";
  s.diameter = c.diameter;
  const Real r = c.diameter / 2;
  // Lattice axes (row, rows, layers) = (x, y, z): layers stack along the loading axis z.
  s.counts = counts_for_box(c.lattice, c.diameter, {c.a1, c.a2, c.height});
  s.x = lattice_positions(c.lattice, c.diameter, s.counts);
  jitter_positions(s.x, c.diameter, imp);
  s.radius.assign(s.x.size(), r);
  Vec3 lo = s.x[0], hi = s.x[0];
  for (const Vec3& p : s.x) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Real zmin = lo.z(), zmax = hi.z();
  // Plates touch the outermost spheres with zero gap: no seating phase to simulate.
  s.tools.push_back(Plane{Vec3(0, 0, zmin - r), Vec3::UnitZ(), Vec3::Zero()});
  s.tools.push_back(Plane{Vec3(0, 0, zmax + r), -Vec3::UnitZ(), Vec3(0, 0, -c.loading_speed)});
  s.loading_tool = 1;
  s.load_direction = Vec3::UnitZ();  // the particles push the top plate up
  // Eq. 10's a1 x a2 under the section rule (docs/model.md, "Section"); the strain gauge is the
  // lattice height H1 (SPEC 5.1). A zero nominal size (a one-row sample) falls back to one
  // diameter. Rows run along x (D apart), rows stack along y (sqrt(3)/2 D apart).
  const SectionChoices sections{
      {c.a1 > 0 ? c.a1 : c.diameter, c.a2 > 0 ? c.a2 : c.diameter},
      {hi.x() - lo.x() + c.diameter, hi.y() - lo.y() + c.diameter},
      {s.counts[0] * c.diameter, s.counts[1] * c.diameter * std::sqrt(3.0) / 2}};
  s.section = c.section;
  s.section_width = sections.pick(c.section).width;
  s.section_height = sections.pick(c.section).height;
  s.gauge_length = zmax - zmin > 0 ? zmax - zmin : c.diameter;
  s.stress_per_force = 1 / (s.section_width * s.section_height);
  s.strain_per_displacement = 1 / s.gauge_length;
  s.modulus_per_stiffness = s.gauge_length / (s.section_width * s.section_height);
  s.default_max_displacement = 0.02 * s.gauge_length;
  s.loading_speed = c.loading_speed;
  s.approach_speed = c.approach_speed;
  return s;
}

}  // namespace dem
