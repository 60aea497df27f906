// Hard cases, fast subset (the full suite is test_hard_cases_slow.cpp): both
// scenes on small lattices (compression at D = 40 mm, 32 particles; a 250 mm beam at D = 30 mm,
// 48 particles) at the edges of the parameter space a calibrator may visit, degenerate samples,
// post-failure rubble, dynamic loading and runs that never peak. Each case converges to a
// sensible result or stops with a named error (tests/hard_cases.h); the outcome is pinned.
// Every row prints as "[hard] | name | command | ..." for docs/stability.md.
//
// The regression tests at the end each guard one hazard of the kernel (docs/stability.md,
// section 5): the situation that exposes it and the outcome the kernel must give there.
#include <cstdlib>

#include "dem/cell_grid.h"
#include "tests/hard_cases.h"

namespace {

using hard::Case;
using hard::Expect;

// Small, fast scenes; every case carries its own step bound.
const std::vector<std::string> kC40 = {"compression.diameter_mm=40", "run.max_steps=100000"};
const std::vector<std::string> kB30 = {"bending.diameter_mm=30", "bending.length_mm=250",
                                       "bending.span_mm=200", "run.max_steps=100000"};

Case compression(std::string name, std::vector<std::string> extra, Expect e, std::string key = "") {
  return Case{std::move(name), "compression", hard::with(kC40, extra), e, std::move(key)};
}
Case bending(std::string name, std::vector<std::string> extra, Expect e, std::string key = "") {
  return Case{std::move(name), "bending", hard::with(kB30, extra), e, std::move(key)};
}

// The material at its edges: strength ratios, bond strengths, E, density, stiffness ratios.
std::vector<Case> material_cases() {
  return {
      // Table 1 on the small lattices: the references for the rows below.
      compression("c40_table1", {}, Expect::Peak),
      bending("b30_table1", {}, Expect::Peak),
      // Strength ratio alpha = sigma_s / sigma_n from 0.02 to 50; bond friction up to 1.
      compression("c40_alpha_0.02", {"material.sigma_s_MPa=0.0148"}, Expect::Peak),
      // Shear-proof bonds break in tension only; the broken lattice then carries the load as a
      // frictional packing that does not soften within 2 % strain: no peak.
      compression("c40_alpha_50", {"material.sigma_s_MPa=37"}, Expect::NoPeak),
      compression("c40_mu_b_1", {"material.mu_b=1.0"}, Expect::NoPeak),
      bending("b30_alpha_0.02", {"material.sigma_s_MPa=0.0148"}, Expect::Peak),
      bending("b30_alpha_50", {"material.sigma_s_MPa=37"}, Expect::Peak),
      bending("b30_mu_b_1", {"material.mu_b=1.0"}, Expect::Peak),
      // Bond strengths 0.01 to 100 MPa at E = 1 GPa: brittle to nearly unbreakable.
      compression("c40_sigma_0.01MPa", {"material.sigma_n_MPa=0.01", "material.sigma_s_MPa=0.005"},
                  Expect::Peak),
      compression("c40_sigma_100MPa", {"material.sigma_n_MPa=100", "material.sigma_s_MPa=50"},
                  Expect::NoPeak),
      // At the fixed Table 1 speed: scaled to this bond (x 0.0135) the beam needs over 10^6 steps.
      bending("b30_sigma_0.01MPa",
              {"material.sigma_n_MPa=0.01", "material.sigma_s_MPa=0.005",
               "bending.loading_speed_scaling=none"},
              Expect::Peak),
      bending("b30_sigma_100MPa", {"material.sigma_n_MPa=100", "material.sigma_s_MPa=50"},
              Expect::NoPeak),
      // E from 0.05 to 20 GPa: at 0.05 GPa the compression sample needs more than the 2 %
      // displacement limit to fail.
      compression("c40_E_0.05GPa", {"material.E_GPa=0.05"}, Expect::NoPeak),
      compression("c40_E_20GPa", {"material.E_GPa=20"}, Expect::Peak),
      // The beam's failure deflection grows as 1 / E: at 0.05 GPa it is close to the 2 % limit.
      bending("b30_E_0.05GPa", {"material.E_GPa=0.05"}, Expect::Converged),
      bending("b30_E_20GPa", {"material.E_GPa=20", "bending.loading_speed_scaling=none"},
              Expect::Peak),
      // Density 100 to 10,000 kg/m^3.
      compression("c40_density_100", {"material.density_kg_m3=100"}, Expect::Peak),
      compression("c40_density_10000", {"material.density_kg_m3=10000"}, Expect::Peak),
      bending("b30_density_100", {"material.density_kg_m3=100"}, Expect::Peak),
      bending("b30_density_10000", {"material.density_kg_m3=10000"}, Expect::Peak),
      // Ks/Kn 0.01 to 1, Kns/Kn 0.05 to 10.
      compression("c40_ks_kn_0.01", {"material.ks_over_kn=0.01"}, Expect::Peak),
      compression("c40_ks_kn_1", {"material.ks_over_kn=1"}, Expect::Peak),
      compression("c40_kns_kn_0.05", {"material.kns_over_kn=0.05"}, Expect::Peak),
      compression("c40_kns_kn_10", {"material.kns_over_kn=10"}, Expect::Peak),
      bending("b30_ks_kn_0.01", {"material.ks_over_kn=0.01"}, Expect::Peak),
      bending("b30_ks_kn_1", {"material.ks_over_kn=1"}, Expect::Peak),
      bending("b30_kns_kn_0.05", {"material.kns_over_kn=0.05"}, Expect::Peak),
      bending("b30_kns_kn_10", {"material.kns_over_kn=10"}, Expect::Peak),
  };
}

// The numerics and the samples at their edges: time step, speed, degenerate samples, no peak,
// refused input.
std::vector<Case> numerics_cases() {
  return {
      // Time-step fraction 0.05 to 0.99. Undamped, 0.99 of the critical step is stable. With
      // the default local damping (0.7) the stable step is about 1 / sqrt(1.7) = 0.77 of the
      // undamped one: 0.99 of it sits at the edge (converges, or stops naming the step).
      compression("c40_dt_0.05", {"run.dt_fraction=0.05"}, Expect::Peak),
      compression("c40_dt_0.99_undamped", {"run.dt_fraction=0.99", "run.damping=none"},
                  Expect::Peak),
      compression("c40_dt_0.99_local", {"run.dt_fraction=0.99"}, Expect::ConvergedOrDiverged),
      bending("b30_dt_0.99_local", {"run.dt_fraction=0.99"}, Expect::ConvergedOrDiverged),
      bending("b30_dt_0.99_viscous", {"run.dt_fraction=0.99", "run.damping=\"viscous\""},
              Expect::ConvergedOrDiverged),
      // Loading speeds from quasi-static to dynamic (1, 10 and 100 m/s).
      compression("c40_speed_1m_s",
                  {"compression.loading_speed_m_s=1", "compression.approach_speed_m_s=1"},
                  Expect::Peak),
      compression("c40_speed_10m_s",
                  {"compression.loading_speed_m_s=10", "compression.approach_speed_m_s=10"},
                  Expect::Peak),
      // The plate crosses the 2 % displacement limit in 4 steps: an impact, no measurement.
      compression("c40_speed_100m_s",
                  {"compression.loading_speed_m_s=100", "compression.approach_speed_m_s=100"},
                  Expect::NoPeak),
      bending("b30_speed_1m_s", {"bending.loading_speed_m_s=1", "bending.approach_speed_m_s=1"},
              Expect::Peak),
      bending("b30_speed_10m_s", {"bending.loading_speed_m_s=10", "bending.approach_speed_m_s=10"},
              Expect::Peak),
      // Degenerate samples: one layer, one row (a column), two particles, one particle; a beam of
      // one layer and a beam of one row.
      compression("c40_one_layer", {"compression.height_mm=1"}, Expect::NoPeak),
      compression("c40_one_column", {"compression.a1_mm=0", "compression.a2_mm=0"}, Expect::Peak),
      compression("c20_two_particles",
                  {"compression.diameter_mm=20", "compression.a1_mm=0", "compression.a2_mm=0",
                   "compression.height_mm=16.33"},
                  Expect::NoPeak),
      compression("c20_one_particle",
                  {"compression.diameter_mm=20", "compression.a1_mm=0", "compression.a2_mm=0",
                   "compression.height_mm=1"},
                  Expect::NoPeak),
      bending("b30_one_layer", {"bending.width_mm=0"}, Expect::Peak),
      // A chain of 9 spheres, the edge case of the energy-balance check (its strict version is
      // the regression test EnergyBalanceCheckDoesNotStopAStableRun).
      bending("b30_one_row", {"bending.width_mm=0", "bending.height_mm=1"},
              Expect::ConvergedOrDiverged),
      bending("b30_layers_vertical", {"bending.stacking=\"height\""}, Expect::Peak),
      // Runs that never reach a peak within the displacement or step limit.
      compression("c40_displacement_limit_0.2mm", {"run.max_displacement_mm=0.2"}, Expect::NoPeak),
      compression("c40_step_limit_100", {"run.max_steps=100"}, Expect::NoPeak),
      // Refused before any work, naming the key.
      bending("b30_span_beyond_lattice", {"bending.span_mm=249"}, Expect::Refused, "span"),
      compression("c40_approach_below_loading", {"compression.approach_speed_m_s=0.001"},
                  Expect::Refused, "compression.approach_speed_m_s"),
      compression("c40_dt_1.2_not_forced", {"run.dt_fraction=1.2"}, Expect::Refused,
                  "run.dt_fraction"),
      compression("c40_kns_kn_0", {"material.kns_over_kn=0"}, Expect::Refused,
                  "material.kns_over_kn"),
  };
}

std::vector<Case> fast_cases() {
  std::vector<Case> all = material_cases();
  for (Case& c : numerics_cases()) all.push_back(std::move(c));
  return all;
}

class HardCase : public testing::TestWithParam<Case> {};

TEST_P(HardCase, ConvergesOrStopsWithANamedError) {
  hard::check_case(GetParam());
}

INSTANTIATE_TEST_SUITE_P(Fast, HardCase, testing::ValuesIn(fast_cases()), hard::param_name);

// ---------------------------------------------------------------------------------------------
// Cases that compare runs

// Dynamic loading must change the result (a rate effect) and keep it finite.
TEST(HardCases, LoadingRateChangesTheStrengthButStaysFinite) {
  const hard::Outcome qs = hard::check_case(compression("c40_quasi_static", {}, Expect::Peak));
  const hard::Outcome fast = hard::check_case(compression(
      "c40_speed_1m_s", {"compression.loading_speed_m_s=1", "compression.approach_speed_m_s=1"},
      Expect::Peak));
  const hard::Outcome faster = hard::check_case(compression(
      "c40_speed_10m_s", {"compression.loading_speed_m_s=10", "compression.approach_speed_m_s=10"},
      Expect::Peak));
  std::printf(
      "[measure] rate effect, compression D = 40 mm: %.4g MPa quasi-static, %.4g MPa at 1 m/s, "
      "%.4g MPa at 10 m/s\n",
      qs.r.peak_stress / 1e6, fast.r.peak_stress / 1e6, faster.r.peak_stress / 1e6);
  EXPECT_GT(std::abs(fast.r.peak_stress / qs.r.peak_stress - 1), 0.05);
  EXPECT_GT(faster.r.peak_stress, fast.r.peak_stress);
}

// Post-failure rubble: crushing on past the peak with the stop rule nearly off (stop_fraction
// 1e-9, displacement limit 15 % strain), most bonds broken and the contact search doing the work.
// The 32-sphere sample shatters: the fragments fly off faster than the plate and the plate force
// drops to exactly 0, which ends the run by the stop rule (stop_fraction must be > 0); so this
// case covers a mostly broken lattice and the contact search over loose fragments, not a long
// crush (docs/stability.md, section 6).
TEST(HardCases, RubbleStaysFiniteAndBounded) {
  const hard::Outcome o = hard::check_case(compression(
      "c40_rubble", {"run.stop_fraction=1e-9", "run.max_displacement_mm=30"}, Expect::Converged));
  const dem::Result& r = o.r;
  std::printf(
      "[measure] rubble: %d of %d bonds broken, %lld steps, final plate displacement %.3g mm\n",
      r.broken_tension + r.broken_shear, r.bonds, static_cast<long long>(r.steps),
      r.curve.displacement.empty() ? 0.0 : r.curve.displacement.back() * 1e3);
  EXPECT_GT(2 * (r.broken_tension + r.broken_shear), r.bonds)
      << "not rubble: most bonds should be broken";
}

// ---------------------------------------------------------------------------------------------
// Regression tests: one hazard each (docs/stability.md, section 5).

// The default time step under the default damping. Cundall local damping shortens the stable step
// to about 1 / sqrt(1 + local_damping) of the undamped critical step (0.767 at 0.7), so the run's
// step is the damped critical step times dt_fraction (dem/critical_step.h damped_critical_step).
// Strong bonds, which keep the lattice intact and elastic for long, are where a step above the
// damped limit shows: both beams must run at the default fraction without diverging.
TEST(HardCaseRegression, DefaultStepIsStableUnderDefaultLocalDamping) {
  hard::check_case(bending("b30_sigma_100MPa_default_dt",
                           {"material.sigma_n_MPa=100", "material.sigma_s_MPa=50"},
                           Expect::NoPeak));
  hard::check_case(bending("b30_alpha_50_default_dt", {"material.sigma_s_MPa=37"}, Expect::Peak));
}

// A blow-up between two divergence checks (run.check_every apart) breaks bonds and drops the load,
// which the stop rule would take for a completed measurement; a final check before any "ok" or
// limit stop prevents that. With sparse checks, or a damping and step close to the stability
// edge, the strong beam must give the stable answer (no_peak at the reference peak, within 2 %)
// or stop as diverged; a forced overcritical step with checks sparser than the run must stop as
// diverged.
TEST(HardCaseRegression, BlowUpBetweenChecksIsNotReportedAsAMeasurement) {
  // At the Table 1 speed, as measured (scaled to this bond the tool would move at 0.84 m/s).
  const std::vector<std::string> strong = {"material.sigma_n_MPa=100", "material.sigma_s_MPa=50",
                                           "bending.loading_speed_scaling=none"};
  const hard::Outcome reference = hard::check_case(
      bending("b30_strong_reference", hard::with(strong, {"run.dt_fraction=0.5"}), Expect::NoPeak));
  for (const Case& c :
       {bending("b30_strong_sparse_checks", hard::with(strong, {"run.check_every=100000"}),
                Expect::ConvergedOrDiverged),
        bending("b30_strong_local0.5_dt0.87",
                hard::with(strong, {"run.local_damping=0.5", "run.dt_fraction=0.87"}),
                Expect::ConvergedOrDiverged)}) {
    const hard::Outcome o = hard::check_case(c);
    if (o.r.status == dem::Status::Diverged) continue;
    EXPECT_EQ(o.r.status, dem::Status::NoPeak) << c.name << ": " << hard::outcome_text(o);
    EXPECT_NEAR(o.r.peak_stress / reference.r.peak_stress, 1, 0.02) << c.name;
  }
  hard::check_case(
      compression("c40_forced_dt_1.5_sparse_checks",
                  {"run.allow_overcritical=true", "run.dt_fraction=1.5", "run.check_every=100000"},
                  Expect::Diverged));
}

// Position jitter is applied before the tools are placed, so the tools touch the perturbed sample
// without overlapping it (an overlap would snap bonds in the first steps and end the run on a
// false peak). No bond may break before the tool has loaded the sample (step 100); a jitter small
// against the bond failure elongation (sigma_n^b / E = 7.4e-4 D) must leave the strength nearly
// unchanged; a large one (0.005 D) lowers it, because the plates then meet one sphere at a time.
TEST(HardCaseRegression, JitteredSampleIsNotPreloadedByTheTools) {
  for (const char* scene : {"compression", "bending"}) {
    const bool c = std::string(scene) == "compression";
    const Case perfect =
        c ? compression("c40_perfect", {}, Expect::Peak) : bending("b30_perfect", {}, Expect::Peak);
    const hard::Outcome p = hard::check_case(perfect);
    for (const double jitter : {0.0005, 0.005}) {
      Case jittered = perfect;
      jittered.name = std::string(c ? "c40" : "b30") + "_jitter_" + std::to_string(jitter);
      jittered.set.push_back("imperfections.position_jitter=" + std::to_string(jitter));
      const hard::Outcome j = hard::check_case(jittered);
      ASSERT_FALSE(j.r.breaks.empty()) << scene;
      EXPECT_GT(j.r.breaks.front().step, 100)
          << scene << ": bonds break before the tool has loaded the sample";
      // The 32-sphere sample's cascade scatters by about 10 % (measured: +10.5 % at 0.0005);
      // the paper's D = 20 mm sample by 0.5 % (2.388 against 2.400 MPa).
      if (jitter < 0.001) {
        EXPECT_NEAR(j.r.peak_stress / p.r.peak_stress, 1, 0.15) << scene;
      }
    }
  }
}

// A run stopped by run.max_steps says so, not "displacement limit reached".
TEST(HardCaseRegression, StepLimitIsNamedInTheMessage) {
  const hard::Outcome o =
      hard::check_case(compression("c40_step_limit", {"run.max_steps=100"}, Expect::NoPeak));
  EXPECT_NE(o.r.message.find("step limit"), std::string::npos) << o.r.message;
}

// The contact grid hashes the occupied cells, so its memory grows with the number of points, not
// with the volume of their bounding box: a fragment that runs away (the contact list is rebuilt
// every step for it until the next divergence check) must not make a dense grid of 1e9 cells.
// Two points 3 m apart with the D = 20 mm cell need a handful of buckets and find each other.
TEST(HardCaseRegression, ContactGridSizeDoesNotScaleWithTheBoundingBoxVolume) {
  const std::vector<dem::Vec3> x{dem::Vec3::Zero(), dem::Vec3(3, 3, 3)};
  const dem::CellGrid grid(x, 0.024);
  EXPECT_LE(grid.buckets(), 16u) << "two points need a handful of cells";
  int near = 0;
  grid.for_each_near(x[1], [&](dem::Index) { ++near; });
  EXPECT_EQ(near, 1);
}

// Inputs at absurd scales are refused by validation, naming the key, before any work: a modulus
// or density that makes omega_max infinite, a diameter that makes the stress NaN, a time-step
// fraction that would step for hours without moving.
TEST(HardCaseRegression, AbsurdScalesAreRefusedBeforeAnyWork) {
  for (const Case& c :
       {compression("c40_E_1e299GPa", {"material.E_GPa=1e299"}, Expect::Refused, "material.E_GPa"),
        compression("c40_density_1e-300", {"material.density_kg_m3=1e-300"}, Expect::Refused,
                    "material.density_kg_m3"),
        compression("c_diameter_1e-300mm",
                    {"compression.diameter_mm=1e-300", "compression.a1_mm=0", "compression.a2_mm=0",
                     "compression.height_mm=1e-300"},
                    Expect::Refused, "compression.diameter_mm"),
        compression("c40_dt_1e-300", {"run.dt_fraction=1e-300"}, Expect::Refused,
                    "run.dt_fraction")})
    hard::check_case(c);
}

// The energy-balance check (kinetic + strain energy against the work of the tools net of the
// damping work) counts the local-damping work with the velocity the leapfrog actually moves at,
// (v(t - dt/2) + v(t + dt/2)) / 2; counted with the undamped force's velocity it overestimates
// the dissipation by about alpha^2 |F|^2 dt^2 / (2 m) per particle and step, which in the fast
// modes of a 9-sphere chain is as large as the dissipation itself. That chain is stable at the
// default step and at 0.6 with a check every step: it must reach its peak.
TEST(HardCaseRegression, EnergyBalanceCheckDoesNotStopAStableRun) {
  hard::check_case(
      bending("b30_one_row", {"bending.width_mm=0", "bending.height_mm=1"}, Expect::Peak));
  hard::check_case(bending(
      "b30_one_row_dt0.6",
      {"bending.width_mm=0", "bending.height_mm=1", "run.dt_fraction=0.6", "run.check_every=1"},
      Expect::Peak));
}

// Viscous damping shortens the stable step as local damping does: a dashpot evaluated with the
// leapfrog's half-step velocity gives 2 / omega (sqrt(1 + z^2) - z) for one mode of damping ratio
// z, and the pair dashpot c = 2 zeta sqrt(m_eff k) damps the lattice's highest mode more than
// zeta (omega_max is about 3 x sqrt(k / m_eff)). The damped critical step uses z = 5 zeta
// (docs/model.md 4.1), so every accepted fraction, 0.9 and 0.99 here, must run to a peak.
TEST(HardCaseRegression, ViscousDampingStepIsStableBelowTheCriticalFraction) {
  for (const char* f : {"0.9", "0.99"}) {
    const std::vector<std::string> set = {std::string("run.dt_fraction=") + f,
                                          "run.damping=\"viscous\""};
    hard::check_case(compression(std::string("c40_viscous_dt") + f, set, Expect::Peak));
    hard::check_case(bending(std::string("b30_viscous_dt") + f, set, Expect::Peak));
  }
}

// A local failure under a tool does not end the measurement (docs/model.md 5.3). With wide
// strength scatter (imperfections.weibull_modulus = 1) a near-zero-strength bond under a tool
// breaks as the tool arrives; the beam vibrates and the tool force dips below half the contact
// load. The run completes only once the load has stayed below the stop fraction for
// run.stop_hold_periods (default 0.5) of the sample's estimated period, so it must find the same
// peak as with the stop rule relaxed (stop_fraction = 1e-9), and still stop earlier than that
// run. With the hold at 0 the dip ends the run below half the true peak; with a tiny shear
// strength (alpha = 0.02) the hold must let the beam break more than 20 bonds.
TEST(HardCaseRegression, LocalFailureUnderAToolDoesNotEndTheMeasurement) {
  const hard::Outcome relaxed = hard::check_case(
      bending("b30_weibull_1_relaxed_stop",
              {"imperfections.weibull_modulus=1", "run.stop_fraction=1e-9"}, Expect::Peak));
  const hard::Outcome o =
      hard::check_case(bending("b30_weibull_1", {"imperfections.weibull_modulus=1"}, Expect::Peak));
  EXPECT_NEAR(o.r.peak_stress, relaxed.r.peak_stress, 1e-9 * relaxed.r.peak_stress)
      << "stopped after " << o.r.steps << " steps with " << o.r.broken_tension + o.r.broken_shear
      << " of " << o.r.bonds << " bonds broken";
  EXPECT_LT(o.r.steps, relaxed.r.steps) << "the hold must still end the run after the true peak";
  // Without the hold the old rule comes back: the dip ends the run on the contact load.
  const hard::Outcome no_hold = hard::check_case(
      bending("b30_weibull_1_no_hold",
              {"imperfections.weibull_modulus=1", "run.stop_hold_periods=0"}, Expect::Peak));
  EXPECT_LT(no_hold.r.peak_stress, 0.5 * relaxed.r.peak_stress);
  // The same dip with a tiny shear strength (alpha = 0.02).
  const hard::Outcome alpha = hard::check_case(
      bending("b30_alpha_0.02_hold", {"material.sigma_s_MPa=0.0148"}, Expect::Peak));
  EXPECT_GT(alpha.r.broken_tension + alpha.r.broken_shear, 20)
      << "peak " << alpha.r.peak_stress << " MPa";
}

// The loading tool losing contact before any break (dem::Result::contact_lost_step): the beam
// slid away on the supports and the later "peak" is a re-contact artefact. The symmetric scene
// holds the beams on tool friction; without it (mu_wall = 0) the b30 beam with layers stacked
// vertically at sigma_b = 2 MPa, loaded at the Table 1 tool speed, loses the nose at step 3,728,
// before any break, and peaks after that. The b30 beam at Table 1 strengths keeps contact.
TEST(HardCaseRegression, LostToolContactIsFlagged) {
  const hard::Outcome slid = hard::check_case(
      bending("b30_sigma_2MPa_frictionless",
              {"material.sigma_n_MPa=2", "material.sigma_s_MPa=2", "material.mu_wall=0",
               "bending.stacking=\"height\"", "bending.loading_speed_scaling=\"none\""},
              Expect::Peak));
  EXPECT_GE(slid.r.contact_lost_step, 0);
  EXPECT_NE(slid.r.warning.find("lost contact"), std::string::npos) << slid.r.warning;
  const hard::Outcome table1 = hard::check_case(bending("b30_table1_contact", {}, Expect::Peak));
  EXPECT_EQ(table1.r.contact_lost_step, -1);
  EXPECT_EQ(table1.r.warning, "");
}

}  // namespace
