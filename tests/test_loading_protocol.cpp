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

// A random prism, D = 12 mm, 48 x 48 x 96 mm, at Table 1.
dem::CompressionScene small_random_prism() {
  dem::CompressionScene c;
  c.lattice = dem::Lattice::Random;
  c.diameter = 0.012;
  c.a1 = c.a2 = 0.048;
  c.height = 0.096;
  return c;
}

TEST(LoadingProtocol, BalancedMatchesASlowTwoSpeedRunInFewerSteps) {
  dem::Material m;
  m.seed = 2;
  const dem::RunOptions opt;
  // The reference: the two-speed protocol at an eighth of the paper's speeds.
  dem::CompressionScene slow = small_random_prism();
  slow.loading_speed /= 8;
  slow.approach_speed /= 8;
  const dem::Result ref = dem::simulate(slow, m, opt);
  // Balanced at the paper's speeds.
  dem::CompressionScene fast = small_random_prism();
  fast.loading_protocol = dem::LoadingProtocol::Balanced;
  const dem::Result r = dem::simulate(fast, m, opt);
  // The same two-speed run at the paper's speeds, for the size of the rate effect.
  const dem::Result plain = dem::simulate(small_random_prism(), m, opt);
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
