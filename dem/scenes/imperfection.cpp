#include "dem/random.h"
#include "dem/scenes/scene.h"

namespace dem {

void jitter_positions(std::vector<Vec3>& x, Real diameter, const Imperfection& imp) {
  if (imp.fraction <= 0) return;
  Rng rng(imp.seed);
  for (Vec3& p : x)
    for (int a = 0; a < 3; ++a) p[a] += imp.fraction * diameter * rng.symmetric();
}

}  // namespace dem
