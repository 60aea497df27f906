// Confined compression (docs/model.md 5.8): the side plates and their servo (dem/servo.h). The
// plates' geometry; without confinement the uniaxial test bit for bit; the servo holding its
// stress; the strength rising with confinement at least as fast as the bond laws imply; and the
// bond friction mu_b steepening that rise.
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

// The uniaxial strength of the prism, once for the tests below.
const dem::Result& uniaxial() {
  static const dem::Result r = dem::simulate(dem::CompressionScene{}, dem::Material{}, {});
  return r;
}

TEST(Confined, SideStressHoldsItsValueWithinOnePercentBeforeThePeak) {
  // A pressure (held first with the platen at rest) and a ratio to the axial stress: every side
  // plate's stress, judged over windows of one contact period, stays within 1 % of its target
  // from the start of the axial loading to the peak, and the mean at the peak is on target.
  for (const dem::CompressionScene& c :
       {prism(dem::Confinement::Pressure, 0.5e6), prism(dem::Confinement::Ratio, 0, 0.1)}) {
    const dem::Result r = dem::simulate(c, dem::Material{}, {});
    SCOPED_TRACE(c.confinement == dem::Confinement::Pressure ? "pressure" : "ratio");
    ASSERT_EQ(r.status, dem::Status::Ok) << r.message;
    EXPECT_LT(r.servo_error, 0.01);
    EXPECT_NEAR(r.confining_stress_at_peak, r.confining_target_at_peak,
                0.01 * r.confining_target_at_peak);
    const Real target = c.confinement == dem::Confinement::Pressure ? 0.5e6 : 0.1 * r.peak_stress;
    EXPECT_NEAR(r.confining_target_at_peak, target, 1e-9 * target);
  }
}

TEST(Confined, StrengthRisesWithConfinementAtLeastAsFastAsTheSideStress) {
  // The bound the bond and contact laws imply. The state (sigma_1, p, p) is the hydrostatic
  // pressure p plus the uniaxial state sigma_1 - p; on a uniform lattice the pressure presses
  // every bond together. Compression eases every break criterion of the bond
  // law (tension, Eqs. 5-7; the edge stress of bending, Eq. 1; shear, Eq. 3 with mu_b >= 0) and
  // raises the friction of the broken contacts, so the deviator the sample carries at its peak
  // cannot fall: sigma_1(p) - p >= sigma_c, a slope d sigma_1 / d p >= 1 (the Tresca limit of a
  // material without friction). A ratio R gives sigma_1 >= sigma_c / (1 - R) the same way.
  const Real sigma_c = uniaxial().peak_stress;
  Real previous = sigma_c;
  for (const Real p : {0.25e6, 0.5e6}) {
    const dem::Result r = dem::simulate(prism(dem::Confinement::Pressure, p), dem::Material{}, {});
    ASSERT_EQ(r.status, dem::Status::Ok) << r.message;
    EXPECT_GT(r.peak_stress, previous) << "p = " << p;
    EXPECT_GE(r.peak_stress - r.confining_stress_at_peak, sigma_c) << "p = " << p;
    previous = r.peak_stress;
  }
  const dem::Result q = dem::simulate(prism(dem::Confinement::Ratio, 0, 0.1), dem::Material{}, {});
  EXPECT_GE(q.peak_stress, sigma_c / (1 - 0.1));
}

TEST(Confined, BondFrictionSteepensTheConfinementSlope) {
  // The bond friction mu_b adds mu_b sigma_n to the bonds' shear strength (Eq. 3): a term that
  // only a compressed bond feels, so the strength gains more per unit of side stress with it.
  // This is what makes the confined test the third calibration target (docs/model.md 5.8).
  auto slope = [](Real mu_b) {
    dem::Material m;
    m.mu_b = mu_b;
    const Real sigma_c = dem::simulate(dem::CompressionScene{}, m, {}).peak_stress;
    const dem::Result r = dem::simulate(prism(dem::Confinement::Pressure, 0.25e6), m, {});
    EXPECT_EQ(r.status, dem::Status::Ok) << r.message;
    return (r.peak_stress - sigma_c) / r.confining_stress_at_peak;
  };
  const Real flat = slope(0), steep = slope(0.5);
  EXPECT_GT(steep, 1.5 * flat) << flat << " " << steep;
}

}  // namespace
