// Uniaxial compression (docs/model.md 5.1, the paper's Fig. 3): an HCP block between two plates,
// the loading axis along the stacking direction; sigma_c = P_max / (a1 a2) (Eq. 10).
#include <cmath>

#include "dem/scenes/scene.h"

namespace dem {

SceneSetup setup_compression(const CompressionScene& c, const Imperfection& imp) {
  SceneSetup s;
  s.name = "compression";
  s.diameter = c.diameter;
  const Real r = c.diameter / 2;
  // Lattice axes (row, rows, layers) = (x, y, z): layers stack along the loading axis z.
  if (c.lattice == Lattice::Random) {
    place_random_packing(s, Vec3(c.a1, c.a2, c.height), c.diameter, c.size_ratio, c.size_distribution, imp.seed);
  } else {
    s.counts = counts_for_box(c.lattice, c.diameter, {c.a1, c.a2, c.height});
    s.x = lattice_positions(c.lattice, c.diameter, s.counts);
    s.radius.assign(s.x.size(), r);
  }
  jitter_positions(s.x, c.diameter, imp);
  Real zmin = s.x[0].z(), zmax = s.x[0].z(), bottom = zmin - s.radius[0], top = zmax + s.radius[0];
  for (size_t i = 0; i < s.x.size(); ++i) {
    zmin = std::min(zmin, s.x[i].z());
    zmax = std::max(zmax, s.x[i].z());
    bottom = std::min(bottom, s.x[i].z() - s.radius[i]);
    top = std::max(top, s.x[i].z() + s.radius[i]);
  }
  // Plates touch the outermost spheres with zero gap: no seating phase to simulate. A random
  // packing was packed against these planes, so its faces are seated.
  s.tools.push_back(Plane{Vec3(0, 0, bottom), Vec3::UnitZ(), Vec3::Zero()});
  s.tools.push_back(Plane{Vec3(0, 0, top), -Vec3::UnitZ(), Vec3(0, 0, -c.loading_speed)});
  s.loading_tool = 1;
  s.load_direction = Vec3::UnitZ();  // the particles push the top plate up
  // Eq. 10 uses the nominal section; the strain gauge is the lattice height H1 (docs/model.md 5.1).
  // A zero nominal size (a one-row sample) falls back to one diameter.
  s.section_width = c.a1 > 0 ? c.a1 : c.diameter;
  s.section_height = c.a2 > 0 ? c.a2 : c.diameter;
  // The lattice's gauge is its centre-to-centre height H1; a random packing's, the plate distance.
  const Real gauge = c.lattice == Lattice::Random ? top - bottom : zmax - zmin;
  s.gauge_length = gauge > 0 ? gauge : c.diameter;
  s.box_volume = c.a1 * c.a2 * c.height;
  s.stress_per_force = 1 / (s.section_width * s.section_height);
  s.strain_per_displacement = 1 / s.gauge_length;
  s.modulus_per_stiffness = s.gauge_length / (s.section_width * s.section_height);
  s.default_max_displacement = 0.02 * s.gauge_length;
  s.loading_speed = c.loading_speed;
  s.approach_speed = c.approach_speed;
  return s;
}

}  // namespace dem
