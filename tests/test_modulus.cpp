// The compression modulus gauged inside the sample (dem/strain_gauge.h, Result::sample_modulus):
// the gauge's strain under a known deformation, and the loading run's modulus against the
// platen value corrected for the tool springs and against a static elastic calculation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <variant>
#include <vector>

#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/modulus_fit.h"
#include "dem/critical_step.h"
#include "dem/scenes/scene.h"
#include "dem/simulate.h"
#include "dem/simulation.h"
#include "dem/strain_gauge.h"
#include "io/config.h"
#include "tests/cli.h"

namespace {

using dem::Real;
using dem::Vec3;

// A small HCP block: 4 x 3 spheres across, 11 layers (132 spheres), the paper's D and Table 1.
dem::CompressionScene small_block() {
  dem::CompressionScene c;
  c.a1 = 0.06;
  c.a2 = 0.06;
  c.height = 0.17;
  return c;
}

TEST(StrainGauge, MeasuresAUniformStrainAndIgnoresTheEnds) {
  std::vector<Vec3> x0;
  for (int k = 0; k < 9; ++k)
    for (int i = 0; i < 3; ++i) x0.emplace_back(0.01 * i, 0.002 * k, 0.02 * k);
  const dem::StrainGauge gauge(x0, Vec3::UnitZ());
  EXPECT_EQ(gauge.size(), 15);  // layers 2-6 of 0-8: the middle half of the height
  EXPECT_NEAR(gauge.length(), 0.08, 1e-15);
  // A uniform shortening of 1e-4 about any point, a rigid translation and a lateral bulge.
  std::vector<Vec3> x = x0;
  for (Vec3& p : x) p = Vec3(1.00003 * p.x(), p.y(), p.z() - 1e-4 * (p.z() - 0.05) + 0.003);
  EXPECT_NEAR(gauge.strain(x), 1e-4, 1e-13);
  // What happens at the ends does not reach the gauge.
  for (size_t i = 0; i < x.size(); ++i)
    if (x0[i].z() < 0.03 || x0[i].z() > 0.13) x[i].z() -= 5e-4;
  EXPECT_NEAR(gauge.strain(x), 1e-4, 1e-13);
  // One layer has no slope to measure.
  const std::vector<Vec3> layer(4, Vec3(0, 0, 0.01));
  EXPECT_TRUE(dem::StrainGauge(layer, Vec3::UnitZ()).empty());
}

// The part of the curve the modulus is fitted over: from 10 % to 40 % of the peak.
std::pair<size_t, size_t> elastic_window(const dem::Result& r) {
  size_t lo = 0, hi = 0;
  while (r.curve.force[lo] < 0.1 * r.peak_force) ++lo;
  while (r.curve.force[hi] < 0.4 * r.peak_force) ++hi;
  return {lo, hi};
}

// Least-squares slope of y against x over samples [lo, hi).
Real slope(const std::vector<Real>& y, const std::vector<Real>& x, size_t lo, size_t hi) {
  Real mx = 0, my = 0;
  for (size_t k = lo; k < hi; ++k) {
    mx += x[k] / static_cast<Real>(hi - lo);
    my += y[k] / static_cast<Real>(hi - lo);
  }
  Real sxy = 0, sxx = 0;
  for (size_t k = lo; k < hi; ++k) {
    sxy += (x[k] - mx) * (y[k] - my);
    sxx += (x[k] - mx) * (x[k] - mx);
  }
  return sxy / sxx;
}

// The platen travels by the sample's shortening plus the compression of the tool springs at
// both ends: each end is n spheres on springs of Kn_wall in parallel (linear, dem/model.cpp).
// Taking P / (n Kn_wall) per end off the travel leaves the shortening of the end layers'
// centre distance H1, whose modulus the gauge inside must match. The paper's 5 x 5 x 15 block
// (a smaller one is mostly end layers, whose lower coordination softens the platen value).
TEST(SampleModulus, AgreesWithThePlatenValueLessTheToolSprings) {
  const dem::CompressionScene c;
  const dem::Material m;
  const dem::Result r = dem::simulate(c, m, {});
  ASSERT_EQ(r.status, dem::Status::Ok) << r.message;
  const dem::SceneSetup s = dem::setup_compression(c);
  const Real bottom = std::get<dem::Plane>(s.tools[0]).point.z();
  const Real top = std::get<dem::Plane>(s.tools[1]).point.z();
  int n_bottom = 0, n_top = 0;
  for (size_t i = 0; i < s.x.size(); ++i) {
    n_bottom += std::abs(s.x[i].z() - s.radius[i] - bottom) < 1e-9;
    n_top += std::abs(s.x[i].z() + s.radius[i] - top) < 1e-9;
  }
  EXPECT_EQ(n_bottom, 25);
  EXPECT_EQ(n_top, 25);
  const Real kn_wall = m.wall_kn_factor * m.youngs_modulus * std::numbers::pi * c.diameter / 4;
  const auto [lo, hi] = elastic_window(r);
  const Real stiffness = slope(r.curve.force, r.curve.displacement, lo, hi);  // dP / d(travel)
  const Real springs = 1 / (n_bottom * kn_wall) + 1 / (n_top * kn_wall);      // [m/N]
  const Real per_stiffness = s.gauge_length / (r.section_width * r.section_height);
  const Real corrected = per_stiffness / (1 / stiffness - springs);
  EXPECT_NEAR(r.sample_modulus / corrected, 1, 0.03)
      << "gauged " << r.sample_modulus << " Pa, corrected platen " << corrected << " Pa";
  // The uncorrected platen value is the softer by the springs' share of the travel, about a
  // quarter.
  EXPECT_GT(springs * stiffness, 0.2);
  EXPECT_LT(r.modulus, 0.8 * r.sample_modulus);
}

// The direct elastic calculation: the same block pressed to a fixed platen displacement in the
// elastic range and left to come to rest; stress over gauged strain at rest is its static
// modulus, which the loading run's secant must reproduce.
TEST(SampleModulus, MatchesTheStaticModulusOfTheBlockAtRest) {
  const dem::CompressionScene c = small_block();
  const dem::Material m;
  const dem::Result r = dem::simulate(c, m, {});
  ASSERT_EQ(r.status, dem::Status::Ok) << r.message;
  const auto [lo, hi] = elastic_window(r);
  const Real hold = r.curve.displacement[(lo + hi) / 2];

  const dem::SceneSetup s = dem::setup_compression(c);
  dem::Model model = dem::build_model(s.x, s.radius, m, s.bond_gap);
  model.tools = s.tools;
  dem::Simulation sim(std::move(model), s.x, {});
  const dem::RunOptions opt;
  sim.set_dt(opt.dt_fraction *
             dem::damped_critical_step(dem::critical_step(sim.model(), sim.state()).dt, opt.damping,
                                       opt.local_damping, opt.viscous_damping));
  const dem::StrainGauge gauge(s.x, s.load_direction);
  while (sim.tool_displacement(s.loading_tool).norm() < hold) sim.step();
  sim.state().tool_speed_factor = 0;  // the platen stops
  for (int k = 0; k < 20000 && (k < 100 || sim.kinetic_energy() > 1e-9 * sim.strain_energy()); ++k)
    sim.step();
  EXPECT_LT(sim.kinetic_energy(), 1e-9 * sim.strain_energy());
  EXPECT_EQ(sim.state().softening_bonds, 0);
  const Real stress =
      sim.state().tool_force[s.loading_tool].dot(s.load_direction) * s.stress_per_force;
  const Real static_modulus = stress / gauge.strain(sim.state().x);
  EXPECT_NEAR(r.sample_modulus / static_modulus, 1, 0.03)
      << "loading run " << r.sample_modulus << " Pa, at rest " << static_modulus << " Pa";
}

// At a fixed geometry and stiffness ratio the modulus is proportional to the particle E (all
// stiffnesses scale with it); with the scaled loading rate the whole run is the same
// dimensionless problem.
TEST(SampleModulus, IsProportionalToTheParticleModulus) {
  const dem::CompressionScene c = small_block();
  dem::Material m;
  const Real e1 = dem::simulate(c, m, {}).sample_modulus;
  m.youngs_modulus *= 3;
  const Real e3 = dem::simulate(c, m, {}).sample_modulus;
  EXPECT_NEAR(e3 / e1, 3, 3 * 1e-3);
}

// Bending has no gauge inside; its modulus stays the flexural one.
TEST(SampleModulus, IsZeroForBending) {
  dem::BendingScene b;
  b.diameter = 0.03;
  b.length = 0.25;
  b.span = 0.2;
  const dem::Result r = dem::simulate(b, dem::Material{}, {});
  EXPECT_EQ(r.sample_modulus, 0);
  EXPECT_TRUE(r.curve.sample_strain.empty());
  EXPECT_GT(r.modulus, 0);
}

// The calibration's pre-step: one run at the base's E and one at E x target / measured reach the
// target, and the fitted E replaces the overrides' own.
TEST(ModulusFit, FitsTheParticleModulusInTwoRuns) {
  cal::CalibrationConfig c;
  c.modulus_GPa = 4;
  c.set = {"compression.diameter_mm=40", "material.E_GPa = 7"};
  std::vector<std::string> lines;
  const cal::ModulusFit fit =
      cal::fit_particle_modulus(c, [&](const std::string& l) { lines.push_back(l); });
  ASSERT_EQ(fit.runs.size(), 2u);
  EXPECT_EQ(lines.size(), 2u);
  EXPECT_EQ(fit.runs[0].particle_E_GPa, 7);
  EXPECT_TRUE(fit.converged);
  EXPECT_NEAR(fit.sample_modulus_GPa / 4, 1, c.rel_tolerance);
  EXPECT_EQ(fit.particle_E_GPa, fit.runs[1].particle_E_GPa);
  EXPECT_NEAR(fit.particle_E_GPa, 7 * 4 / fit.runs[0].sample_modulus_GPa, 1e-12);
  ASSERT_EQ(c.set.size(), 2u);
  EXPECT_EQ(c.set[0], "compression.diameter_mm=40");
  EXPECT_EQ(c.set[1], cal::modulus_override(fit.particle_E_GPa));
  // The forward made from the result runs at the fitted E.
  const io::RunConfig rc = cal::make_forward(c).config(cal::SceneKind::Bending, {0.74, 0.37, 0});
  EXPECT_EQ(rc.material.youngs_modulus, fit.particle_E_GPa * 1e9);
}

TEST(ModulusFit, TargetKeyIsReadAndRangeChecked) {
  const cal::CalibrationConfig c =
      cal::parse_calibration(toml::parse("[targets]\nmodulus_GPa = 5.0\n"), "cal.toml");
  EXPECT_EQ(c.modulus_GPa, 5);
  try {
    cal::parse_calibration(toml::parse("[targets]\nmodulus_GPa = 0.001\n"), "cal.toml");
    FAIL() << "a modulus below the range was accepted";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("targets.modulus_GPa"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("GPa"), std::string::npos) << e.what();
  }
}

// `icedem calibrate --modulus-GPa`: the target, the modulus achieved and its error in the JSON,
// the fitted E in the overrides that reproduce the runs.
TEST(ModulusCli, CalibrateReportsTheModulusBesideTheStrengths) {
  const std::string small =
      " --set compression.diameter_mm=40 --set bending.diameter_mm=24 --set bending.length_mm=300"
      " --set bending.span_mm=240";
  const cli::Output o = cli::icedem(
      "calibrate --sigma-c 2 --sigma-f 1 --modulus-GPa 2.5 --max-evaluations 1 --no-sensitivity"
      " --json --quiet --out \"\"" +
          small,
      cli::temp_dir("test_modulus"));
  ASSERT_TRUE(o.code == 0 || o.code == 4) << o.err;
  EXPECT_EQ(cli::json_number(o.out, "modulus_GPa", "targets"), 2.5) << o.out;
  EXPECT_NEAR(cli::json_number(o.out, "modulus_GPa", "achieved"), 2.5, 0.025) << o.out;
  EXPECT_LT(std::abs(cli::json_number(o.out, "modulus", "relative_error")), 0.01) << o.out;
  EXPECT_NE(o.out.find("\"modulus_fit\": {"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("\"material.E_GPa="), std::string::npos) << o.out;
}

}  // namespace
