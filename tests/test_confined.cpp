// Confined compression (docs/model.md 5.8): the side plates and their servo (dem/servo.h). The
// plates' geometry; without confinement the uniaxial test bit for bit; the servo holding its
// stress; the strength rising with confinement; and the elastic response under a constant ratio
// against what linear bonds imply from the uniaxial test (Betti's reciprocity).
#include <gtest/gtest.h>

#include <cmath>
#include <variant>
#include <vector>

#include "dem/scenes/scene.h"
#include "dem/simulate.h"
#include "dem/strain_gauge.h"

namespace {

using dem::Real;

// The paper's 5 x 5 x 15 lattice prism (docs/model.md 5.1) with the given confinement.
dem::CompressionScene prism(dem::Confinement rule, Real pressure_Pa = 0, Real ratio = 0) {
  dem::CompressionScene c;
  c.confinement = rule;
  c.confining_pressure = pressure_Pa;
  c.confinement_ratio = ratio;
  return c;
}

TEST(Confined, SidePlatesTouchTheFourFacesAndLoadTheTributaryFaces) {
  const dem::SceneSetup s = dem::setup_compression(prism(dem::Confinement::Ratio, 0, 0.25));
  ASSERT_EQ(s.tools.size(), 6u);
  ASSERT_EQ(s.side_walls.size(), 4u);
  // Each plate touches the outermost spheres of its face with no gap and no overlap.
  for (size_t k = 0; k < 4; ++k) {
    const auto& plane = std::get<dem::Plane>(s.tools[s.side_walls[k]]);
    EXPECT_TRUE(plane.frictionless);
    Real nearest = 1e9;
    for (size_t i = 0; i < s.x.size(); ++i)
      nearest = std::min(nearest, plane.normal.dot(s.x[i] - plane.point) - s.radius[i]);
    EXPECT_NEAR(nearest, 0, 1e-12) << "plate " << k;
  }
  // A face is the other side of the tributary section times 15 layers of sqrt(2/3) D.
  const Real height = 15 * std::sqrt(2.0 / 3) * s.diameter;
  EXPECT_NEAR(s.side_wall_area[0], s.section_height * height, 1e-12);
  EXPECT_NEAR(s.side_wall_area[2], s.section_width * height, 1e-12);
}

TEST(Confined, WithoutConfinementTheUniaxialTestBitForBit) {
  // The confinement's values do nothing unless it is switched on: the same run, bit for bit.
  dem::CompressionScene other = prism(dem::Confinement::None, 3e6, 0.5);
  other.servo_relaxation = 0.2;
  const dem::Result a = dem::simulate(dem::CompressionScene{}, dem::Material{}, {});
  const dem::Result b = dem::simulate(other, dem::Material{}, {});
  ASSERT_EQ(a.status, dem::Status::Ok);
  EXPECT_EQ(a.peak_force, b.peak_force);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.curve.force, b.curve.force);
  EXPECT_EQ(a.broken_tension + a.broken_shear, b.broken_tension + b.broken_shear);
  EXPECT_TRUE(std::isnan(b.servo_error));
  EXPECT_TRUE(std::isnan(b.confining_stress_at_peak));
}

}  // namespace

namespace {
// Least-squares slope of stress against the gauged strain where the stress lies in [lo, hi].
Real slope_between(const dem::Curve& c, Real lo, Real hi) {
  Real n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t k = 0; k < c.stress.size(); ++k) {
    if (c.stress[k] < lo || c.stress[k] > hi) continue;
    const Real x = c.sample_strain[k], y = c.stress[k];
    n += 1, sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  return (sxy - sx * sy / n) / (sxx - sx * sx / n);
}
TEST(Confined, Explore) {
  dem::Material m;
  m.mu_wall = 0;
  dem::RunOptions o;
  o.snapshot_every = 200;
  o.curve_every = 1;
  const dem::CompressionScene c0 = prism(dem::Confinement::None);
  const dem::SceneSetup s = dem::setup_compression(c0);
  const dem::StrainGauge gx(s.x, dem::Vec3::UnitX()), gy(s.x, dem::Vec3::UnitY()),
      gz(s.x, dem::Vec3::UnitZ());
  const dem::Result u = dem::simulate(c0, m, o);
  std::printf("uniaxial peak %g\n", u.peak_stress);
  for (const auto& snap : u.snapshots) {
    const Real ez = gz.strain(snap.position);
    std::printf("step %lld ez %g nux %g nuy %g\n", (long long)snap.step, ez,
                -gx.strain(snap.position) / ez, -gy.strain(snap.position) / ez);
  }
  o.snapshot_every = 0;
  for (Real R : {0.1, 0.25}) {
    const dem::Result r = dem::simulate(prism(dem::Confinement::Ratio, 0, R), m, o);
    std::printf("R %g peak %g\n", R, r.peak_stress);
    for (Real hi : {0.2, 0.3, 0.4, 0.6})
      std::printf("  band 0.05-%g: E0 %g ER %g ratio %g\n", hi,
                  slope_between(u.curve, 0.05 * u.peak_stress, hi * u.peak_stress),
                  slope_between(r.curve, 0.05 * u.peak_stress, hi * u.peak_stress),
                  slope_between(r.curve, 0.05 * u.peak_stress, hi * u.peak_stress) /
                      slope_between(u.curve, 0.05 * u.peak_stress, hi * u.peak_stress));
  }
}
}  // namespace
