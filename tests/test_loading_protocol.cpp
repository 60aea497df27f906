// The loading protocols of dem/loading_protocol.h (docs/model.md 5.7): the unbalanced force
// ratio and the balanced speed factor against their closed forms, and a random sample whose
// strength under the balanced protocol matches a slow two-speed reference in fewer steps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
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

// A random prism at Table 1, D = 12 mm, 48 x 48 x 96 mm, packing `seed`, loaded under
// `protocol` at the paper's speeds over `slower`.
dem::Result run_prism(dem::LoadingProtocol protocol, Real slower, std::uint64_t seed) {
  dem::CompressionScene c;
  c.lattice = dem::Lattice::Random;
  c.diameter = 0.012;
  c.a1 = c.a2 = 0.048;
  c.height = 0.096;
  c.loading_speed /= slower;
  c.approach_speed /= slower;
  c.loading_protocol = protocol;
  dem::Material m;
  m.seed = seed;
  const dem::Result r = dem::simulate(c, m, dem::RunOptions{});
  EXPECT_EQ(r.status, dem::Status::Ok) << r.message;
  return r;
}

TEST(LoadingProtocol, BalancedMatchesASlowTwoSpeedEnsembleInFewerSteps) {
  // Paired seeds 1-6: the reference is the two-speed protocol at an eighth of the paper's
  // speeds; the balanced protocol and the two-speed one (for the size of the rate effect) run at
  // the paper's speeds. A single sample's error is within its own scatter (about 1 %), so the
  // ensemble means are compared. Measured: the reference 0.2420 MPa in 41,015 steps, balanced
  // +0.39 % in 11,065, the fast two-speed runs +1.42 % in 6,813.
  Real ref = 0, balanced = 0, plain = 0;
  dem::Step ref_steps = 0, balanced_steps = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const dem::Result a = run_prism(dem::LoadingProtocol::TwoSpeed, 8, seed);
    const dem::Result b = run_prism(dem::LoadingProtocol::Balanced, 1, seed);
    ref += a.peak_stress;
    balanced += b.peak_stress;
    plain += run_prism(dem::LoadingProtocol::TwoSpeed, 1, seed).peak_stress;
    ref_steps += a.steps;
    balanced_steps += b.steps;
  }
  EXPECT_NEAR(balanced / ref, 1, 0.01);
  EXPECT_LT(std::abs(balanced - ref), 0.5 * std::abs(plain - ref));
  EXPECT_LT(balanced_steps, ref_steps / 3);
}

}  // namespace
