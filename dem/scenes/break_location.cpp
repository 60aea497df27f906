// Where the bonds broke, against where each test's failure should begin: bending in the
// tension half near mid-span, compression away from the platens (docs/model.md).
#include <algorithm>
#include <variant>

#include "dem/scenes/scene.h"

namespace dem {

namespace {
// Loading tool displacement at time t, interpolated on the recorded curve [m].
Real displacement_at(const Curve& c, Real t) {
  if (c.time.empty()) return 0;
  const auto it = std::upper_bound(c.time.begin(), c.time.end(), t);
  if (it == c.time.begin()) return c.displacement.front();
  if (it == c.time.end()) return c.displacement.back();
  const size_t k = static_cast<size_t>(it - c.time.begin());
  const Real w = (t - c.time[k - 1]) / (c.time[k] - c.time[k - 1]);
  return c.displacement[k - 1] + w * (c.displacement[k] - c.displacement[k - 1]);
}
}  // namespace

void locate_breaks(const SceneSetup& s, Step peak_step, Result& r) {
  r.breaks_before_peak = 0;
  for (const BreakEvent& e : r.breaks) r.breaks_before_peak += e.step <= peak_step;
  Real z_lo = s.x[0].z(), z_hi = s.x[0].z();
  for (const Vec3& p : s.x) {
    z_lo = std::min(z_lo, p.z());
    z_hi = std::max(z_hi, p.z());
  }
  const Vec3 tool0 = std::visit([](const auto& t) { return t.point; }, s.tools[s.loading_tool]);
  if (s.name == "bending") {
    // The nose sits at mid-span; the beam's neutral axis starts at mid-height and follows it.
    const Real beam_height = z_hi - z_lo + s.diameter;
    Index in_zone = 0;
    for (const BreakEvent& e : r.breaks) {
      if (e.step > peak_step) continue;
      const Real neutral_z = (z_lo + z_hi) / 2 - displacement_at(r.curve, e.time);
      in_zone += e.position.z() < neutral_z && std::abs(e.position.x() - tool0.x()) <= beam_height;
    }
    if (r.breaks_before_peak > 0)
      r.tension_zone_break_fraction =
          static_cast<Real>(in_zone) / static_cast<Real>(r.breaks_before_peak);
  } else {
    // Platens: every plane tool, the loading one displaced against its load direction.
    for (const BreakEvent& e : r.breaks) {
      bool near = false;
      for (size_t t = 0; t < s.tools.size(); ++t) {
        const auto* plane = std::get_if<Plane>(&s.tools[t]);
        if (!plane) continue;
        Vec3 origin = plane->point;
        if (static_cast<Index>(t) == s.loading_tool)
          origin -= s.load_direction * displacement_at(r.curve, e.time);
        near = near || plane->normal.dot(e.position - origin) <= s.diameter;
      }
      r.breaks_near_platens += near;
      r.breaks_near_platens_before_peak += near && e.step <= peak_step;
    }
  }
}

}  // namespace dem
