// The loading protocols of dem/loading_protocol.h (docs/model.md 5.7): the unbalanced force
// ratio and the balanced speed factor against their closed forms, and a random sample whose
// strength under the balanced protocol matches a slow two-speed reference in fewer steps.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "dem/loading_protocol.h"
#include "dem/simulate.h"

namespace {

using dem::Real;
using dem::Vec3;

TEST(LoadingProtocol, UnbalancedForceRatioIsTheSumOfForceMagnitudesOverTheLoad) {
  const std::vector<Vec3> f{Vec3(3, 4, 0), Vec3(0, 0, -2), Vec3::Zero(), Vec3(-1, 2, 2)};
  EXPECT_DOUBLE_EQ(dem::unbalanced_force_ratio(f, 20), (5.0 + 2.0 + 0.0 + 3.0) / 20);
  // No load to compare with: no ratio, whatever the forces.
  EXPECT_EQ(dem::unbalanced_force_ratio(f, 0), 0);
  EXPECT_EQ(dem::unbalanced_force_ratio(f, -5), 0);
  EXPECT_EQ(dem::unbalanced_force_ratio({}, 20), 0);
}

TEST(LoadingProtocol, BalancedFactorIsTheBoundOverTheRatioAtMostOne) {
  EXPECT_DOUBLE_EQ(dem::balanced_speed_factor(0.04, 0.01), 0.25);
  EXPECT_DOUBLE_EQ(dem::balanced_speed_factor(0.02, 0.01), 0.5);
  EXPECT_EQ(dem::balanced_speed_factor(0.01, 0.01), 1);
  EXPECT_EQ(dem::balanced_speed_factor(0.001, 0.01), 1);
  EXPECT_EQ(dem::balanced_speed_factor(0, 0.01), 1);
  EXPECT_EQ(dem::balanced_speed_factor(std::numeric_limits<Real>::infinity(), 0.01), 1);
  EXPECT_EQ(dem::balanced_speed_factor(std::numeric_limits<Real>::quiet_NaN(), 0.01), 1);
}

// A random prism at Table 1, D = 12 mm, 48 x 48 x 96 mm, loaded under `protocol` at the
// paper's speeds over `slower`.
dem::Result run_prism(dem::LoadingProtocol protocol, Real slower) {
  dem::CompressionScene c;
  c.lattice = dem::Lattice::Random;
  c.diameter = 0.012;
  c.a1 = c.a2 = 0.048;
  c.height = 0.096;
  c.loading_speed /= slower;
  c.approach_speed /= slower;
  c.loading_protocol = protocol;
  dem::Material m;
  m.seed = 2;
  return dem::simulate(c, m, dem::RunOptions{});
}

TEST(LoadingProtocol, BalancedMatchesASlowTwoSpeedRunInFewerSteps) {
  // The reference: the two-speed protocol at an eighth of the paper's speeds; the balanced
  // protocol and the two-speed one (for the size of the rate effect) at the paper's speeds.
  const dem::Result ref = run_prism(dem::LoadingProtocol::TwoSpeed, 8);
  const dem::Result r = run_prism(dem::LoadingProtocol::Balanced, 1);
  const dem::Result plain = run_prism(dem::LoadingProtocol::TwoSpeed, 1);
  ASSERT_EQ(ref.status, dem::Status::Ok) << ref.message;
  ASSERT_EQ(r.status, dem::Status::Ok) << r.message;
  ASSERT_EQ(plain.status, dem::Status::Ok) << plain.message;
  // Measured: the slow reference 0.2504 MPa in 6,589 steps, balanced +0.9 % in 1,654, the fast
  // two-speed run +2.5 % in 1,136.
  EXPECT_NEAR(r.peak_stress / ref.peak_stress, 1, 0.015);
  EXPECT_LT(std::abs(r.peak_stress - ref.peak_stress),
            0.5 * std::abs(plain.peak_stress - ref.peak_stress));
  EXPECT_LT(r.steps, ref.steps / 3);
}

}  // namespace
