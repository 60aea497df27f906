// Hard cases, full suite (ctest label "slow", not in `make test`): the paper-size
// scenes of examples/ (compression 5 x 5 x 15 at D = 20 mm, 375 particles; the 500 mm beam at
// D = 16 mm, 775 particles) at the edges of the parameter space, small particles (D = 5 mm in
// the compression box, about 21,000 particles), the time-step fraction from 0.05 to 0.99, dynamic
// loading, seeded imperfections, degenerate samples and rubble. Same harness and rules as the fast
// subset (tests/hard_cases.h): every case bounded, converging sensibly or stopping with a named
// error, its outcome pinned; rows print as "[hard] | ..." for docs/stability.md.
//
//   ctest -L slow --output-on-failure      (or ./test_hard_cases_slow in build/tests)
#include "tests/hard_cases.h"

namespace {

using hard::Case;
using hard::Expect;

const std::vector<std::string> kBound = {"run.max_steps=2000000"};

Case compression(std::string name, std::vector<std::string> extra, Expect e, std::string key = "") {
  return Case{std::move(name), "compression", hard::with(kBound, extra), e, std::move(key)};
}
Case bending(std::string name, std::vector<std::string> extra, Expect e, std::string key = "") {
  return Case{std::move(name), "bending", hard::with(kBound, extra), e, std::move(key)};
}

// The material at its edges, on the paper-size samples.
std::vector<Case> material_cases() {
  return {
      compression("c20_table1", {}, Expect::Peak),
      bending("b16_table1", {}, Expect::Peak),
      // alpha = sigma_s / sigma_n from 0.02 to 50, mu_b to 1.
      compression("c20_alpha_0.02", {"material.sigma_s_MPa=0.0148"}, Expect::Peak),
      compression("c20_alpha_50", {"material.sigma_s_MPa=37"}, Expect::Converged),
      compression("c20_mu_b_1", {"material.mu_b=1.0"}, Expect::Converged),
      compression("c20_mu_b_1_alpha_1", {"material.mu_b=1.0", "material.sigma_s_MPa=0.74"},
                  Expect::Converged),
      bending("b16_alpha_0.02", {"material.sigma_s_MPa=0.0148"}, Expect::Peak),
      bending("b16_alpha_50", {"material.sigma_s_MPa=37"}, Expect::Converged),
      bending("b16_mu_b_1", {"material.mu_b=1.0"}, Expect::Converged),
      // Bond strengths 0.01 to 100 MPa at E = 1 GPa.
      compression("c20_sigma_0.01MPa", {"material.sigma_n_MPa=0.01", "material.sigma_s_MPa=0.005"},
                  Expect::Peak),
      compression("c20_sigma_100MPa", {"material.sigma_n_MPa=100", "material.sigma_s_MPa=50"},
                  Expect::NoPeak),
      bending("b16_sigma_0.01MPa", {"material.sigma_n_MPa=0.01", "material.sigma_s_MPa=0.005"},
              Expect::Peak),
      bending("b16_sigma_100MPa", {"material.sigma_n_MPa=100", "material.sigma_s_MPa=50"},
              Expect::NoPeak),
      // E 0.05 to 20 GPa, density 100 to 10,000 kg/m^3.
      compression("c20_E_0.05GPa", {"material.E_GPa=0.05"}, Expect::Converged),
      compression("c20_E_20GPa", {"material.E_GPa=20"}, Expect::Peak),
      bending("b16_E_0.05GPa", {"material.E_GPa=0.05"}, Expect::Converged),
      bending("b16_E_20GPa", {"material.E_GPa=20"}, Expect::Peak),
      compression("c20_density_100", {"material.density_kg_m3=100"}, Expect::Peak),
      compression("c20_density_10000", {"material.density_kg_m3=10000"}, Expect::Peak),
      bending("b16_density_100", {"material.density_kg_m3=100"}, Expect::Peak),
      bending("b16_density_10000", {"material.density_kg_m3=10000"}, Expect::Peak),
      // Ks/Kn 0.01 to 1, Kns/Kn 0.05 to 10.
      compression("c20_ks_kn_0.01", {"material.ks_over_kn=0.01"}, Expect::Peak),
      compression("c20_ks_kn_1", {"material.ks_over_kn=1"}, Expect::Peak),
      compression("c20_kns_kn_0.05", {"material.kns_over_kn=0.05"}, Expect::Peak),
      compression("c20_kns_kn_10", {"material.kns_over_kn=10"}, Expect::Peak),
      bending("b16_ks_kn_0.01", {"material.ks_over_kn=0.01"}, Expect::Peak),
      bending("b16_ks_kn_1", {"material.ks_over_kn=1"}, Expect::Peak),
      bending("b16_kns_kn_0.05", {"material.kns_over_kn=0.05"}, Expect::Peak),
      bending("b16_kns_kn_10", {"material.kns_over_kn=10"}, Expect::Peak),
      // A corner: every stiffness and strength ratio at its edge at once.
      compression(
          "c20_corner_soft_weak_light",
          {"material.E_GPa=0.05", "material.density_kg_m3=100", "material.sigma_n_MPa=0.01",
           "material.sigma_s_MPa=0.0002", "material.ks_over_kn=0.01", "material.kns_over_kn=0.05"},
          Expect::Converged),
      compression("c20_corner_stiff_strong_heavy",
                  {"material.E_GPa=20", "material.density_kg_m3=10000", "material.sigma_n_MPa=100",
                   "material.sigma_s_MPa=5000", "material.mu_b=1", "material.ks_over_kn=1",
                   "material.kns_over_kn=10"},
                  Expect::Converged),
  };
}

// The numerics and the samples at their edges, on the paper-size samples.
std::vector<Case> numerics_cases() {
  return {
      // Time-step fraction 0.05 to 0.99, each damping.
      compression("c20_dt_0.05", {"run.dt_fraction=0.05"}, Expect::Peak),
      compression("c20_dt_0.3", {"run.dt_fraction=0.3"}, Expect::Peak),
      compression("c20_dt_0.95", {"run.dt_fraction=0.95"}, Expect::ConvergedOrDiverged),
      compression("c20_dt_0.99", {"run.dt_fraction=0.99"}, Expect::ConvergedOrDiverged),
      compression("c20_dt_0.99_undamped", {"run.dt_fraction=0.99", "run.damping=\"none\""},
                  Expect::Peak),
      compression("c20_dt_0.99_viscous", {"run.dt_fraction=0.99", "run.damping=\"viscous\""},
                  Expect::ConvergedOrDiverged),
      bending("b16_dt_0.05", {"run.dt_fraction=0.05"}, Expect::Converged),
      bending("b16_dt_0.99", {"run.dt_fraction=0.99"}, Expect::ConvergedOrDiverged),
      bending("b30_dt_0.05",
              {"bending.diameter_mm=30", "bending.length_mm=250", "bending.span_mm=200",
               "run.dt_fraction=0.05"},
              Expect::Converged),
      // Dynamic loading: 1 and 10 m/s.
      compression("c20_speed_1m_s",
                  {"compression.loading_speed_m_s=1", "compression.approach_speed_m_s=1"},
                  Expect::Peak),
      compression("c20_speed_10m_s",
                  {"compression.loading_speed_m_s=10", "compression.approach_speed_m_s=10"},
                  Expect::Peak),
      bending("b16_speed_1m_s", {"bending.loading_speed_m_s=1", "bending.approach_speed_m_s=1"},
              Expect::Peak),
      // An impact at 1,600 times the quasi-static speed: the load dips below the stop fraction
      // and bounces back before the stop rule's hold (docs/model.md 5.3) is over, and the
      // displacement limit may come with the load up: ok or no_peak, either named.
      bending("b16_speed_10m_s", {"bending.loading_speed_m_s=10", "bending.approach_speed_m_s=10"},
              Expect::Converged),
      // Seeded strength scatter (Weibull m = 1, the widest allowed): weak bonds under the tools
      // fail at first contact, and the run must still measure the sample's peak (the small-beam
      // version is test_hard_cases.cpp, LocalFailureUnderAToolDoesNotEndTheMeasurement).
      compression("c20_weibull_1", {"imperfections.weibull_modulus=1"}, Expect::Peak),
      bending("b16_weibull_1", {"imperfections.weibull_modulus=1"}, Expect::Peak),
      // Degenerate samples at D = 20 / 16 mm.
      compression("c20_one_layer", {"compression.height_mm=1"}, Expect::NoPeak),
      compression("c20_one_column", {"compression.a1_mm=0", "compression.a2_mm=0"},
                  Expect::Converged),
      compression("c20_one_row_of_layers", {"compression.a2_mm=0"}, Expect::Converged),
      bending("b16_one_layer", {"bending.width_mm=0"}, Expect::Converged),
      bending("b16_one_row", {"bending.width_mm=0", "bending.height_mm=1"}, Expect::Converged),
      // Rubble: crushed on past the peak with the stop rule nearly off.
      compression("c20_rubble", {"run.stop_fraction=1e-9", "run.max_displacement_mm=40"},
                  Expect::Converged),
      compression("c20_rubble_weak",
                  {"run.stop_fraction=1e-9", "run.max_displacement_mm=40",
                   "material.sigma_n_MPa=0.1", "material.sigma_s_MPa=0.05"},
                  Expect::Converged),
  };
}

std::vector<Case> slow_cases() {
  std::vector<Case> all = material_cases();
  for (Case& c : numerics_cases()) all.push_back(std::move(c));
  return all;
}

class HardCaseSlow : public testing::TestWithParam<Case> {};

TEST_P(HardCaseSlow, ConvergesOrStopsWithANamedError) {
  hard::check_case(GetParam());
}

INSTANTIATE_TEST_SUITE_P(Full, HardCaseSlow, testing::ValuesIn(slow_cases()), hard::param_name);

// Small particles: D = 5 mm in the paper's compression box, about 21,000 particles and 90,000
// bonds. Velocities are sampled every 2,000 steps (a snapshot holds every particle).
TEST(HardCasesSlow, SmallParticlesInThePaperBox) {
  Case c = compression("c5_table1", {"compression.diameter_mm=5"}, Expect::Peak);
  c.snapshot_every = 2000;
  const hard::Outcome o = hard::check_case(c);
  std::printf("[measure] D = 5 mm: %d particles, %d bonds, %lld steps, %.1f s, sigma_c %.4g MPa\n",
              o.r.particles, o.r.bonds, static_cast<long long>(o.r.steps), o.r.wall_s,
              o.r.peak_stress / 1e6);
}

// The time-step fraction moves a perfect lattice's peak only by its cascade scatter
// (docs/model.md 5.4): the spread over 0.05 to 0.95 of the damped critical step, reported, with a
// loose bound.
TEST(HardCasesSlow, TimeStepFractionScatter) {
  std::vector<double> peaks;
  for (const char* f : {"0.05", "0.2", "0.5", "0.8", "0.95"}) {
    const hard::Outcome o = hard::check_case(compression(
        std::string("c20_dt_scan_") + f, {std::string("run.dt_fraction=") + f}, Expect::Peak));
    peaks.push_back(o.r.peak_stress / 1e6);
  }
  double lo = peaks[0], hi = peaks[0], mean = 0;
  for (double p : peaks) lo = std::min(lo, p), hi = std::max(hi, p), mean += p / peaks.size();
  std::printf(
      "[measure] dt_fraction 0.05 / 0.2 / 0.5 / 0.8 / 0.95: sigma_c %.4g / %.4g / %.4g / %.4g / "
      "%.4g MPa, "
      "mean %.4g, range %.1f %% of the mean\n",
      peaks[0], peaks[1], peaks[2], peaks[3], peaks[4], mean, 100 * (hi - lo) / mean);
  EXPECT_LT((hi - lo) / mean, 0.15);
}

}  // namespace
