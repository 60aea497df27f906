// Hard cases, fast subset (issue 8, item 1; the full suite is test_hard_cases_slow.cpp): both
// scenes on small lattices (compression at D = 40 mm, 32 particles; a 250 mm beam at D = 30 mm,
// 48 particles) at the edges of the parameter space a calibrator may visit, degenerate samples,
// post-failure rubble, dynamic loading and runs that never peak. Each case converges to a
// sensible result or stops with a named error (tests/hard_cases.h); the outcome is pinned.
// Every row prints as "[hard] | name | command | ..." for docs/stability.md.
//
// The regression tests at the end reproduce bugs found by this suite in code this file does not
// own; they are skipped (GTEST_SKIP, naming the bug) until the bug is fixed.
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

std::vector<Case> fast_cases() {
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
      compression("c40_sigma_0.01MPa", {"material.sigma_n_MPa=0.01", "material.sigma_s_MPa=0.005"}, Expect::Peak),
      compression("c40_sigma_100MPa", {"material.sigma_n_MPa=100", "material.sigma_s_MPa=50"}, Expect::NoPeak),
      // At the fixed Table 1 speed: scaled to this bond (x 0.0135) the beam needs over 10^6 steps.
      bending("b30_sigma_0.01MPa", {"material.sigma_n_MPa=0.01", "material.sigma_s_MPa=0.005",
                                    "bending.loading_speed_scaling=none"}, Expect::Peak),
      bending("b30_sigma_100MPa", {"material.sigma_n_MPa=100", "material.sigma_s_MPa=50"}, Expect::NoPeak),
      // E from 0.05 to 20 GPa: at 0.05 GPa the compression sample needs more than the 2 %
      // displacement limit to fail.
      compression("c40_E_0.05GPa", {"material.E_GPa=0.05"}, Expect::NoPeak),
      compression("c40_E_20GPa", {"material.E_GPa=20"}, Expect::Peak),
      // The beam's failure deflection grows as 1 / E: at 0.05 GPa it is close to the 2 % limit.
      bending("b30_E_0.05GPa", {"material.E_GPa=0.05"}, Expect::Converged),
      bending("b30_E_20GPa", {"material.E_GPa=20", "bending.loading_speed_scaling=none"}, Expect::Peak),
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
      // Time-step fraction 0.05 to 0.99. Undamped, 0.99 of the critical step is stable. With
      // the default local damping (0.7) the stable step is about 1 / sqrt(1.7) = 0.77 of the
      // undamped one: 0.99 of it sits at the edge (converges, or stops naming the step).
      compression("c40_dt_0.05", {"run.dt_fraction=0.05"}, Expect::Peak),
      compression("c40_dt_0.99_undamped", {"run.dt_fraction=0.99", "run.damping=none"}, Expect::Peak),
      compression("c40_dt_0.99_local", {"run.dt_fraction=0.99"}, Expect::ConvergedOrDiverged),
      bending("b30_dt_0.99_local", {"run.dt_fraction=0.99"}, Expect::ConvergedOrDiverged),
      bending("b30_dt_0.99_viscous", {"run.dt_fraction=0.99", "run.damping=\"viscous\""}, Expect::ConvergedOrDiverged),
      // Loading speeds from quasi-static to dynamic (1, 10 and 100 m/s).
      compression("c40_speed_1m_s", {"compression.loading_speed_m_s=1", "compression.approach_speed_m_s=1"}, Expect::Peak),
      compression("c40_speed_10m_s", {"compression.loading_speed_m_s=10", "compression.approach_speed_m_s=10"},
                  Expect::Peak),
      // The plate crosses the 2 % displacement limit in 4 steps: an impact, no measurement.
      compression("c40_speed_100m_s", {"compression.loading_speed_m_s=100", "compression.approach_speed_m_s=100"},
                  Expect::NoPeak),
      bending("b30_speed_1m_s", {"bending.loading_speed_m_s=1", "bending.approach_speed_m_s=1"}, Expect::Peak),
      bending("b30_speed_10m_s", {"bending.loading_speed_m_s=10", "bending.approach_speed_m_s=10"}, Expect::Peak),
      // Degenerate samples: one layer, one row (a column), two particles, one particle; a beam of
      // one layer and a beam of one row.
      compression("c40_one_layer", {"compression.height_mm=1"}, Expect::NoPeak),
      compression("c40_one_column", {"compression.a1_mm=0", "compression.a2_mm=0"}, Expect::Peak),
      compression("c20_two_particles",
                  {"compression.diameter_mm=20", "compression.a1_mm=0", "compression.a2_mm=0", "compression.height_mm=16.33"},
                  Expect::NoPeak),
      compression("c20_one_particle",
                  {"compression.diameter_mm=20", "compression.a1_mm=0", "compression.a2_mm=0", "compression.height_mm=1"},
                  Expect::NoPeak),
      bending("b30_one_layer", {"bending.width_mm=0"}, Expect::Peak),
      // A chain of 9 spheres: stable, but the energy-balance check of commit 01752d3 stops it as
      // diverged (regression test EnergyBalanceCheckDoesNotStopAStableRun, BUG 7).
      bending("b30_one_row", {"bending.width_mm=0", "bending.height_mm=1"}, Expect::ConvergedOrDiverged),
      bending("b30_layers_vertical", {"bending.stacking=\"height\""}, Expect::Peak),
      // Runs that never reach a peak within the displacement or step limit.
      compression("c40_displacement_limit_0.2mm", {"run.max_displacement_mm=0.2"}, Expect::NoPeak),
      compression("c40_step_limit_100", {"run.max_steps=100"}, Expect::NoPeak),
      // Refused before any work, naming the key.
      bending("b30_span_beyond_lattice", {"bending.span_mm=249"}, Expect::Refused, "span"),
      compression("c40_approach_below_loading", {"compression.approach_speed_m_s=0.001"}, Expect::Refused,
                  "compression.approach_speed_m_s"),
      compression("c40_dt_1.2_not_forced", {"run.dt_fraction=1.2"}, Expect::Refused, "run.dt_fraction"),
      compression("c40_kns_kn_0", {"material.kns_over_kn=0"}, Expect::Refused, "material.kns_over_kn"),
  };
}

class HardCase : public testing::TestWithParam<Case> {};

TEST_P(HardCase, ConvergesOrStopsWithANamedError) { hard::check_case(GetParam()); }

INSTANTIATE_TEST_SUITE_P(Fast, HardCase, testing::ValuesIn(fast_cases()), hard::param_name);

// ---------------------------------------------------------------------------------------------
// Cases that compare runs

// Dynamic loading must change the result (a rate effect) and keep it finite.
TEST(HardCases, LoadingRateChangesTheStrengthButStaysFinite) {
  const hard::Outcome qs = hard::check_case(compression("c40_quasi_static", {}, Expect::Peak));
  const hard::Outcome fast =
      hard::check_case(compression("c40_speed_1m_s", {"compression.loading_speed_m_s=1", "compression.approach_speed_m_s=1"},
                                   Expect::Peak));
  const hard::Outcome faster =
      hard::check_case(compression("c40_speed_10m_s", {"compression.loading_speed_m_s=10", "compression.approach_speed_m_s=10"},
                                   Expect::Peak));
  std::printf("[measure] rate effect, compression D = 40 mm: %.4g MPa quasi-static, %.4g MPa at 1 m/s, %.4g MPa at 10 m/s\n",
              qs.r.peak_stress / 1e6, fast.r.peak_stress / 1e6, faster.r.peak_stress / 1e6);
  EXPECT_GT(std::abs(fast.r.peak_stress / qs.r.peak_stress - 1), 0.05);
  EXPECT_GT(faster.r.peak_stress, fast.r.peak_stress);
}

// Post-failure rubble: crushing on past the peak with the stop rule nearly off (stop_fraction
// 1e-9, displacement limit 15 % strain), most bonds broken and the contact search doing the work.
// Measured: the 32-sphere sample shatters, the fragments fly off faster than the plate (41 x its
// speed) and the plate force drops to exactly 0 at 0.63 mm, which ends the run by the stop rule
// (stop_fraction must be > 0); so this case covers a mostly broken lattice and the contact
// search over loose fragments, not a long crush (docs/stability.md, "What remains").
TEST(HardCases, RubbleStaysFiniteAndBounded) {
  const hard::Outcome o = hard::check_case(
      compression("c40_rubble", {"run.stop_fraction=1e-9", "run.max_displacement_mm=30"}, Expect::Converged));
  const dem::Result& r = o.r;
  std::printf("[measure] rubble: %d of %d bonds broken, %lld steps, final plate displacement %.3g mm\n",
              r.broken_tension + r.broken_shear, r.bonds, static_cast<long long>(r.steps),
              r.curve.displacement.empty() ? 0.0 : r.curve.displacement.back() * 1e3);
  EXPECT_GT(2 * (r.broken_tension + r.broken_shear), r.bonds) << "not rubble: most bonds should be broken";
}

// ---------------------------------------------------------------------------------------------
// Regression tests for bugs found by this suite in code this file does not own (docs/stability.md,
// "Findings"). BUGs 1-7 are fixed and each test now guards its fix; BUGs 8 and 9 are open (skipped).

// BUG 1, fixed in the working tree by the kernel change of 20:30-20:35 (dem/critical_step.h
// damped_critical_step; r.dt = opt.dt_fraction * r.dt_critical in dem/simulate.cpp). Before it, the
// critical step was that of the undamped system, but Cundall local damping shortens the stable
// step to about 1 / sqrt(1 + local_damping) of it, 0.767 at the default 0.7 (measured: the b30 beam
// at sigma_n^b = 100 MPa was stable at dt_fraction 0.78 and diverged at 0.79), so the default
// dt_fraction 0.8 was above the limit: that beam diverged at step 320, the paper's D = 16 mm beam
// at 100 MPa at step 23936, b30 with alpha = 50 at step 320.
TEST(HardCaseRegression, DefaultStepIsStableUnderDefaultLocalDamping) {
  hard::check_case(bending("b30_sigma_100MPa_default_dt", {"material.sigma_n_MPa=100", "material.sigma_s_MPa=50"},
                           Expect::NoPeak));
  hard::check_case(bending("b30_alpha_50_default_dt", {"material.sigma_s_MPa=37"}, Expect::Peak));
}

// BUG 2 (dem/simulate.cpp: the divergence check ran only when step % check_every == 0 and the stop
// rule set Status::Ok without one): a blow-up that breaks bonds and drops the load between two
// checks was reported as a completed measurement. Measured with the kernel built at 20:21: with
// run.check_every = 100000 the b30 beam at sigma_n^b = 100 MPa ended "ok" at 1.42 MPa after 324
// steps (the stable result is no_peak at 26 MPa); at the default check_every = 64, local_damping
// 0.5 with dt_fraction 0.87 ended "ok" at 0.95 MPa after 181 steps. Either run must now give the
// stable answer or stop as Diverged; a forced overcritical step with checks sparser than the run
// must stop as Diverged.
TEST(HardCaseRegression, BlowUpBetweenChecksIsNotReportedAsAMeasurement) {
  // At the Table 1 speed, as measured (scaled to this bond the tool would move at 0.84 m/s).
  const std::vector<std::string> strong = {"material.sigma_n_MPa=100", "material.sigma_s_MPa=50",
                                           "bending.loading_speed_scaling=none"};
  const hard::Outcome reference =
      hard::check_case(bending("b30_strong_reference", hard::with(strong, {"run.dt_fraction=0.5"}), Expect::NoPeak));
  for (const Case& c :
       {bending("b30_strong_sparse_checks", hard::with(strong, {"run.check_every=100000"}), Expect::ConvergedOrDiverged),
        bending("b30_strong_local0.5_dt0.87", hard::with(strong, {"run.local_damping=0.5", "run.dt_fraction=0.87"}),
                Expect::ConvergedOrDiverged)}) {
    const hard::Outcome o = hard::check_case(c);
    if (o.r.status == dem::Status::Diverged) continue;
    EXPECT_EQ(o.r.status, dem::Status::NoPeak) << c.name << ": " << hard::outcome_text(o);
    EXPECT_NEAR(o.r.peak_stress / reference.r.peak_stress, 1, 0.02) << c.name;
  }
  hard::check_case(compression("c40_forced_dt_1.5_sparse_checks",
                               {"run.allow_overcritical=true", "run.dt_fraction=1.5", "run.check_every=100000"},
                               Expect::Diverged));
}

// BUG 3 (dem/simulate.cpp: the position jitter was applied after setup_compression / setup_bending
// placed the tools against the unjittered lattice): with imperfections.position_jitter > 0 the end
// particles started inside the plates (the beam inside the nose and supports) by up to jitter x D.
// The overlap forces snapped bonds in the first steps and the stop rule fired: at 0.005,
// compression D = 40 mm ended "ok" after 13 steps at 0.82 MPa. Fixed: the scenes jitter the
// lattice before placing the tools. A jitter small against the bond failure elongation
// (sigma_n^b / E = 7.4e-4 D) must leave the strength nearly unchanged; a large one (0.005 D,
// seven times that elongation) lowers it, because the plates then meet one sphere at a time, but
// no bond may break before the tool has loaded the sample.
TEST(HardCaseRegression, JitteredSampleIsNotPreloadedByTheTools) {
  for (const char* scene : {"compression", "bending"}) {
    const bool c = std::string(scene) == "compression";
    const Case perfect = c ? compression("c40_perfect", {}, Expect::Peak) : bending("b30_perfect", {}, Expect::Peak);
    const hard::Outcome p = hard::check_case(perfect);
    for (const double jitter : {0.0005, 0.005}) {
      Case jittered = perfect;
      jittered.name = std::string(c ? "c40" : "b30") + "_jitter_" + std::to_string(jitter);
      jittered.set.push_back("imperfections.position_jitter=" + std::to_string(jitter));
      const hard::Outcome j = hard::check_case(jittered);
      ASSERT_FALSE(j.r.breaks.empty()) << scene;
      EXPECT_GT(j.r.breaks.front().step, 100) << scene << ": bonds break before the tool has loaded the sample";
      // The 32-sphere sample's cascade scatters by about 10 % (measured: +10.5 % at 0.0005);
      // the paper's D = 20 mm sample by 0.5 % (2.388 against 2.400 MPa).
      if (jitter < 0.001) {
        EXPECT_NEAR(j.r.peak_stress / p.r.peak_stress, 1, 0.15) << scene;
      }
    }
  }
}

// BUG 4 (dem/simulate.cpp: r.message is preset to "displacement limit reached ..." and the loop
// ends on `disp >= max_disp || step >= opt.max_steps` without saying which): a run stopped by
// run.max_steps says it reached the displacement limit.
TEST(HardCaseRegression, StepLimitIsNamedInTheMessage) {
  const hard::Outcome o = hard::check_case(compression("c40_step_limit", {"run.max_steps=100"}, Expect::NoPeak));
  EXPECT_NE(o.r.message.find("step limit"), std::string::npos) << o.r.message;
}

// BUG 5 (dem/cell_grid.h, CellGrid::build: dims = extent / cell per axis, clamped at 1024, and
// start_ holds one entry per cell): the grid's memory and build time grow with the cube of the
// particles' bounding box, not with their number. Two particles 3 m apart on a diagonal with the
// D = 20 mm cell (0.024 m) make 2e6 cells (94 ms per build, measured); 6 m, 1.6e7 cells (0.7 s);
// from 24.6 m on the clamp gives 1024^3 = 1.07e9 cells, 4.3 GB for start_ alone. The contact list
// is rebuilt whenever a loose particle moved half a skin, i.e. every step for a fast fragment,
// and a runaway particle is only stopped at the next divergence check (up to
// run.check_every = 100000 steps later). Suggested fix: hash the occupied cells (a table sized
// to the number of points), or grow the cell until the cell count is O(number of points).
TEST(HardCaseRegression, ContactGridSizeDoesNotScaleWithTheBoundingBoxVolume) {
  const std::vector<dem::Vec3> x{dem::Vec3::Zero(), dem::Vec3(3, 3, 3)};
  const dem::CellGrid grid(x, 0.024);
  EXPECT_LE(grid.buckets(), 16u) << "two points need a handful of cells";
  int near = 0;
  grid.for_each_near(x[1], [&](dem::Index) { ++near; });
  EXPECT_EQ(near, 1);
}

// BUG 6 (dem/params.cpp validate() bounds sizes, moduli and densities only by > 0 and finite;
// dem/critical_step.cpp `out.dt = omega > 0 ? 2 / omega : 1e300` turns a non-finite omega_max into
// a step of 1e300 s): inputs at absurd scales pass validation and fail inside the run. Measured:
// material.E_GPa = 1e299 or density_kg_m3 = 1e-300 give omega_max = inf, dt = 1e300 s and
// "diverged at step 1 (t = 6135719910778963786...)" with a 300-digit time; diameter_mm = 1e-300
// (a1 = a2 = 0, height_mm = 1e-300) gives peak_stress = NaN (0 x an infinite 1 / D^2);
// run.dt_fraction = 1e-300 is accepted and steps without moving until run.max_steps (2e7 by
// default, hours). Suggested fix: physical ranges in validate() (for example D >= 1e-4 m, E and
// rho within a few decades of ice, dt_fraction >= 1e-3) and a refusal when omega_max is not finite.
TEST(HardCaseRegression, AbsurdScalesAreRefusedBeforeAnyWork) {
  for (const Case& c :
       {compression("c40_E_1e299GPa", {"material.E_GPa=1e299"}, Expect::Refused, "material.E_GPa"),
        compression("c40_density_1e-300", {"material.density_kg_m3=1e-300"}, Expect::Refused, "material.density_kg_m3"),
        compression("c_diameter_1e-300mm",
                    {"compression.diameter_mm=1e-300", "compression.a1_mm=0", "compression.a2_mm=0",
                     "compression.height_mm=1e-300"},
                    Expect::Refused, "compression.diameter_mm"),
        compression("c40_dt_1e-300", {"run.dt_fraction=1e-300"}, Expect::Refused, "run.dt_fraction")})
    hard::check_case(c);
}

// BUG 7 (introduced by commit 01752d3: dem/simulation.cpp Simulation::integrate accumulates the
// local-damping work as (fd . v_now) dt with v_now = v(t - dt/2) + dt/2 F / m from the undamped
// force, and dem/simulate.cpp stops a run when kinetic + strain energy > 1.1 (W - damping work) +
// 0.05 W): the damping work is overestimated by about alpha^2 |F|^2 dt^2 / (2 m) per particle and
// step, which is comparable to the dissipation itself in fast modes, so a stable run can hold
// "more energy than the tools put in". Measured on the b30 one-row beam (9 spheres, a chain):
// "diverged at step 64 ... 0.000335 J against 0.000253 J net of damping" at the default
// dt_fraction 0.8, at step 31 with check_every = 1 and dt_fraction 0.6; stepping the same model
// by hand at 0.6 the fastest particle stays at 0.045-0.067 m/s (the nose moves at 0.05 m/s) for
// 400 steps while the ratio held / (W - damping work) peaks at 1.29 (step 30) and falls below 1:
// nothing blows up. Undamped, dt_fraction 0.99 runs to the peak (1.34 MPa). Suggested fix: count
// the damping work with the velocity the step actually uses, (v(t - dt/2) + v(t + dt/2)) / 2,
// and the kinetic energy with synchronised velocities; or give the check a tolerance that
// covers the leapfrog's O(dt^2) energy error.
TEST(HardCaseRegression, EnergyBalanceCheckDoesNotStopAStableRun) {
  hard::check_case(bending("b30_one_row", {"bending.width_mm=0", "bending.height_mm=1"}, Expect::Peak));
  hard::check_case(
      bending("b30_one_row_dt0.6", {"bending.width_mm=0", "bending.height_mm=1", "run.dt_fraction=0.6", "run.check_every=1"},
              Expect::Peak));
}

// BUG 8, FIXED (dem/critical_step.cpp damped_critical_step returned dt_crit unchanged for
// Damping::Viscous; found by this suite, docs/stability.md "Findings"). Like Cundall local damping
// (BUG 1), a dashpot evaluated with the leapfrog's half-step velocity shortens the stable step:
// for one mode of damping ratio z it is 2 / omega (sqrt(1 + z^2) - z). The pair dashpot
// c = 2 zeta sqrt(m_eff k) (zeta = run.viscous_damping, 0.05) damps the lattice's highest mode
// more than zeta because omega_max is about 3 x sqrt(k / m_eff) (docs/model.md), so the run
// diverges below the accepted fraction 1. Measured (c40 and b30, viscous, zeta = 0.05): stable at
// dt_fraction 0.8 and 0.85; "diverged at step 48" (c40) and "step 128" (b30) at 0.9, step 24 / 28
// at 0.95, step 19 / 21 at 0.99. The outcome is a named error, so the cases above accept it, but
// every accepted fraction should be stable as it is for local damping. Suggested fix:
// damped_critical_step(dt, Viscous, zeta) = dt (sqrt(1 + z^2) - z) with z = 3 zeta (0.86 at the
// default; or z from omega_max and the smallest pair frequency). Fixed with z = 5 zeta, which
// also covers zeta = 0.2 (stable at 0.3, diverged at 0.5 of the undamped step).
TEST(HardCaseRegression, ViscousDampingStepIsStableBelowTheCriticalFraction) {
  for (const char* f : {"0.9", "0.99"}) {
    const std::vector<std::string> set = {std::string("run.dt_fraction=") + f, "run.damping=\"viscous\""};
    hard::check_case(compression(std::string("c40_viscous_dt") + f, set, Expect::Peak));
    hard::check_case(bending(std::string("b30_viscous_dt") + f, set, Expect::Peak));
  }
}

// BUG 9, fixed (dem/simulate.cpp, the stop rule; found by the slow suite's b16_weibull_1,
// docs/stability.md "Findings"). With wide strength scatter (imperfections.weibull_modulus = 1)
// a near-zero-strength bond under a tool breaks as the tool arrives; the beam vibrates, the
// tool force dips below half the contact load and SPEC 5.3 taken literally ended the run as a
// completed measurement ("ok") with the contact load as the peak: b30 "ok" after 61 steps at
// 0.187 MPa with 1 of 163 bonds broken, while the same beam with the stop rule relaxed
// (stop_fraction = 1e-9) carries 0.961 MPa (21 breaks). The fix: the load must stay below the
// stop fraction for run.stop_hold_periods (default 0.5) of the sample's estimated period
// 2 pi sqrt(M delta_peak / P_peak). Measured on b30: holds 0 and 0.1 still stop on the dip,
// 0.2 and above find the true peak (weibull m = 1 and alpha = 0.02 alike).
TEST(HardCaseRegression, LocalFailureUnderAToolDoesNotEndTheMeasurement) {
  const hard::Outcome relaxed = hard::check_case(
      bending("b30_weibull_1_relaxed_stop", {"imperfections.weibull_modulus=1", "run.stop_fraction=1e-9"}, Expect::Peak));
  const hard::Outcome o = hard::check_case(bending("b30_weibull_1", {"imperfections.weibull_modulus=1"}, Expect::Peak));
  EXPECT_NEAR(o.r.peak_stress, relaxed.r.peak_stress, 1e-9 * relaxed.r.peak_stress)
      << "stopped after " << o.r.steps << " steps with " << o.r.broken_tension + o.r.broken_shear << " of " << o.r.bonds
      << " bonds broken";
  EXPECT_LT(o.r.steps, relaxed.r.steps) << "the hold must still end the run after the true peak";
  // Without the hold the old rule comes back: the dip ends the run on the contact load.
  const hard::Outcome no_hold = hard::check_case(
      bending("b30_weibull_1_no_hold", {"imperfections.weibull_modulus=1", "run.stop_hold_periods=0"}, Expect::Peak));
  EXPECT_LT(no_hold.r.peak_stress, 0.5 * relaxed.r.peak_stress);
  // The same dip with a tiny shear strength (alpha = 0.02): 0.180 MPa without the hold.
  const hard::Outcome alpha = hard::check_case(bending("b30_alpha_0.02_hold", {"material.sigma_s_MPa=0.0148"}, Expect::Peak));
  EXPECT_GT(alpha.r.broken_tension + alpha.r.broken_shear, 20) << "peak " << alpha.r.peak_stress << " MPa";
}

// The loading tool losing contact before any break (dem::Result::contact_lost_step). With strong
// bonds the paper's beam slides along its length on the supports (mu_wall = 0.1), leaves the
// nose and is loaded again later: the "peak" (6.95 MPa at sigma_b = 2 MPa, at 5.7 mm) is a
// re-contact artefact (docs/parametric_study.md). The b30 beam at sigma_b = 2 MPa does the same
// from step 2,207. The b30 beam at Table 1 strengths slides too (1.4 mm by step 4,000) and loses
// contact from step 2,564, but after its peak (step 1,143): not flagged.
TEST(HardCaseRegression, LostToolContactIsFlagged) {
  const hard::Outcome slid = hard::check_case(bending(
      "b30_sigma_2MPa", {"material.sigma_n_MPa=2", "material.sigma_s_MPa=2"}, Expect::Peak));
  EXPECT_GE(slid.r.contact_lost_step, 0);
  EXPECT_NE(slid.r.warning.find("lost contact"), std::string::npos) << slid.r.warning;
  const hard::Outcome table1 = hard::check_case(bending("b30_table1_contact", {}, Expect::Peak));
  EXPECT_EQ(table1.r.contact_lost_step, -1);
  EXPECT_EQ(table1.r.warning, "");
}

}  // namespace
