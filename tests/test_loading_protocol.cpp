// The loading protocols of dem/loading_protocol.h (docs/model.md 5.7): the unbalanced force
// ratio, the balanced speed factor, the paced approach's speed and the approach's taper against
// their closed forms; a small beam whose tapered approach ends before its first bond softens,
// with the same bits on one and two threads; and a random sample whose strength under the balanced
// and the paced protocols matches a slow two-speed reference in fewer steps.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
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

TEST(LoadingProtocol, PacedSpeedIsTheRateTimesTheDisplacementOverThePeriod) {
  // f / (2 pi) sqrt(P delta / M): f = pi, P = 8 N, delta = 2 m, M = 1 kg gives 2 m/s.
  EXPECT_DOUBLE_EQ(dem::paced_speed(std::numbers::pi, 8, 2, 1), 2);
  // Nothing to time before the tool carries a load or has moved.
  EXPECT_EQ(dem::paced_speed(1, 0, 2, 1), 0);
  EXPECT_EQ(dem::paced_speed(1, -3, 2, 1), 0);
  EXPECT_EQ(dem::paced_speed(1, 8, 0, 1), 0);
  EXPECT_EQ(dem::paced_speed(1, 8, 2, 0), 0);
}

TEST(LoadingProtocol, PacedApproachGrowsALinearSampleByEToTheRatePerPeriod) {
  // A mass M on a spring K (P = K delta) driven at the paced speed: d delta / dt = f delta / T
  // with T = 2 pi sqrt(M / K), so delta, and the load with it, grows by exp(f) in one period,
  // whatever K and M.
  const Real f = 0.7, k = 3e5, mass = 0.9;
  const Real period = 2 * std::numbers::pi * std::sqrt(mass / k);
  const int n = 100000;
  const Real dt = period / n;
  Real delta = 1e-6;
  for (int i = 0; i < n; ++i) {  // midpoint rule
    const Real half = delta + 0.5 * dt * dem::paced_speed(f, k * delta, delta, mass);
    delta += dt * dem::paced_speed(f, k * half, half, mass);
  }
  EXPECT_NEAR(delta / 1e-6, std::exp(f), 1e-6);
}

TEST(LoadingProtocol, ApproachTaperIsLinearInTheUtilizationBetweenItsBounds) {
  // All of the approach's excess speed up to u_a, none from u_b on, (u_b - u) / (u_b - u_a)
  // between.
  EXPECT_EQ(dem::approach_taper(0, 0.5, 0.9), 1);
  EXPECT_EQ(dem::approach_taper(0.5, 0.5, 0.9), 1);
  EXPECT_DOUBLE_EQ(dem::approach_taper(0.6, 0.5, 0.9), 0.75);
  EXPECT_DOUBLE_EQ(dem::approach_taper(0.7, 0.5, 0.9), 0.5);
  EXPECT_DOUBLE_EQ(dem::approach_taper(0.8, 0.5, 0.9), 0.25);
  EXPECT_EQ(dem::approach_taper(0.9, 0.5, 0.9), 0);
  EXPECT_EQ(dem::approach_taper(0.95, 0.5, 0.9), 0);
  // Equal bounds: a step at u_b; 1 and 1 (no taper) keep the whole approach below the first
  // softening.
  EXPECT_EQ(dem::approach_taper(0.79, 0.8, 0.8), 1);
  EXPECT_EQ(dem::approach_taper(0.8, 0.8, 0.8), 0);
  EXPECT_EQ(dem::approach_taper(0.999, 1, 1), 1);
}

// The small lattice beam of the calibration tests (D = 24 mm, 300 mm long, a 240 mm span) with a
// position jitter, at a loading speed of 0.0125 m/s and the paper's approach speed, 0.05 m/s.
dem::Result run_small_beam(Real taper_from, Real taper_to, int threads = 1) {
  dem::BendingScene b;
  b.diameter = 0.024;
  b.length = 0.300;
  b.span = 0.240;
  b.loading_speed = 0.0125;
  b.taper_from_utilization = taper_from;
  b.taper_to_utilization = taper_to;
  dem::Material m;
  m.position_jitter = 0.0005;
  dem::RunOptions o;
  o.threads = threads;
  const dem::Result r = dem::simulate(b, m, o);
  EXPECT_EQ(r.status, dem::Status::Ok) << r.message;
  return r;
}

TEST(LoadingProtocol, TaperedApproachMeetsTheFirstSofteningAtTheLoadingSpeed) {
  // Without a taper the first bond softens while the nose still moves at the approach speed;
  // tapered between utilizations 0.5 and 0.9 the approach has ended before it (the speed is the
  // loading speed exactly), in more steps than the untapered approach and fewer than a run at
  // the loading speed throughout.
  const dem::Result fast = run_small_beam(1, 1), tapered = run_small_beam(0.5, 0.9);
  ASSERT_GT(fast.softening_step, 0);
  ASSERT_GT(tapered.softening_step, 0);
  EXPECT_DOUBLE_EQ(fast.softening_speed, fast.approach_speed);
  EXPECT_EQ(tapered.softening_speed, tapered.loading_speed);
  EXPECT_GT(tapered.approach_speed, 2 * tapered.loading_speed);
  EXPECT_GT(tapered.softening_step, fast.softening_step);
  // The approach over at a utilization of 0.01: nearly all of it at the loading speed.
  const dem::Result slow = run_small_beam(0.01, 0.01);
  EXPECT_EQ(slow.softening_speed, slow.loading_speed);
  EXPECT_LT(tapered.softening_step, slow.softening_step);
  // The same bits on two threads: the utilization is a maximum, whatever the order.
  const dem::Result two = run_small_beam(0.5, 0.9, 2);
  EXPECT_EQ(two.steps, tapered.steps);
  EXPECT_EQ(two.softening_step, tapered.softening_step);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(two.peak_stress),
            std::bit_cast<std::uint64_t>(tapered.peak_stress));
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

TEST(LoadingProtocol, BalancedAndPacedMatchASlowTwoSpeedEnsembleInFewerSteps) {
  // Paired seeds 1-6: the reference is the two-speed protocol at an eighth of the paper's
  // speeds; the balanced and the paced protocols and the two-speed one (for the size of the rate
  // effect) run at the paper's speeds. A single sample's error is within its own scatter (about
  // 1 %), so the ensemble means are compared. Measured: the reference 0.2420 MPa in 6,835 steps,
  // balanced +0.39 % in 1,844, paced (f = 1) +0.57 % in 2,079, the fast two-speed runs +1.42 %.
  Real ref = 0, balanced = 0, paced = 0, plain = 0;
  Real ref_modulus = 0, balanced_modulus = 0, paced_modulus = 0;
  dem::Step ref_steps = 0, balanced_steps = 0, paced_steps = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const dem::Result a = run_prism(dem::LoadingProtocol::TwoSpeed, 8, seed);
    const dem::Result b = run_prism(dem::LoadingProtocol::Balanced, 1, seed);
    const dem::Result p = run_prism(dem::LoadingProtocol::Paced, 1, seed);
    ref += a.peak_stress;
    balanced += b.peak_stress;
    paced += p.peak_stress;
    plain += run_prism(dem::LoadingProtocol::TwoSpeed, 1, seed).peak_stress;
    ref_modulus += a.sample_modulus;
    balanced_modulus += b.sample_modulus;
    paced_modulus += p.sample_modulus;
    ref_steps += a.steps;
    balanced_steps += b.steps;
    paced_steps += p.steps;
  }
  EXPECT_NEAR(balanced / ref, 1, 0.01);
  EXPECT_LT(std::abs(balanced - ref), 0.5 * std::abs(plain - ref));
  EXPECT_LT(balanced_steps, ref_steps / 3);
  EXPECT_NEAR(paced / ref, 1, 0.01);
  EXPECT_LT(std::abs(paced - ref), 0.5 * std::abs(plain - ref));
  EXPECT_LT(paced_steps, ref_steps / 3);
  // The modulus is read on the approach (10-40 % of the peak): at a constant 0.05 m/s it reads
  // far low (measured 0.212 GPa against 0.384), the paced approach to the same top speed keeps
  // it (0.393).
  EXPECT_NEAR(paced_modulus / ref_modulus, 1, 0.05);
  EXPECT_LT(balanced_modulus, 0.75 * ref_modulus);
}

}  // namespace
