// The random-packing sample of a scene (docs/model.md, "Random packings").
#include "dem/packing_cache.h"
#include "dem/scenes/scene.h"

namespace dem {

// Spheres closer than 1 % of their radius sum are bonded: the packing's near contacts, 5-6 per
// sphere (tests/test_random_packing.cpp), as the bonded dense packings of the DEM literature.
constexpr Real kRandomBondGap = 0.01;

void place_random_packing(SceneSetup& s, const Vec3& box, Real mean_diameter, Real size_ratio,
                          SizeDistribution distribution, std::uint64_t seed, Real top_tilt,
                          const PackingHook& hook) {
  RandomPackingSpec spec;
  spec.box = box;
  spec.d_min = 2 * mean_diameter / (1 + size_ratio);  // uniform: mean (d_min + d_max) / 2 = D
  spec.d_max = size_ratio * spec.d_min;
  spec.distribution = size_ratio > 1 ? distribution : SizeDistribution::Monodisperse;
  spec.seed = seed;
  spec.top_tilt = top_tilt;
  const RandomPacking p = pack_random_cached(spec, hook);  // built once per spec and seed
  s.x = p.x;
  s.radius = p.radius;
  s.bond_gap = kRandomBondGap;
  s.box = box;
  s.packing = p.protocol;
}

}  // namespace dem
