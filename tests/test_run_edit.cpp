// Typed edits of the parsed scene files (calibrate/dem/run_edit.h) against the `--set` strings that
// are printed for them: a calibration point, a replica's time step, a realization's seed, every
// kind of validation variant and a fitted particle modulus each make exactly the configuration
// that `icedem run <base> --set ...` reads, and the `reproduce` lines of a calibration's report,
// run, give the calibration's own strengths bit for bit.
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/dem/ensemble.h"
#include "calibrate/dem/run_edit.h"
#include "calibrate/dem/validate.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/calibration_result.h"
#include "dem/simulate.h"
#include "io/config.h"

namespace {

// The small scene of tests/test_calibrate_dem.cpp, with a jitter so that seeds differ.
const std::vector<std::string> kSmall = {"compression.diameter_mm=40",
                                         "bending.diameter_mm=24",
                                         "bending.length_mm=300",
                                         "bending.span_mm=240",
                                         "bending.loading_speed_m_s=0.0125",
                                         "imperfections.position_jitter=0.0005"};

// Bond parameters whose decimals do not end early, and whose SI values differ from a binary
// multiplication by 1e6 (the decimal shift of io::to_si is what a file gets).
const cal::Point kPoint{1.33802664817325, 0.4989141321, 0.2345678901};

cal::CalibrationConfig small_config() {
  cal::CalibrationConfig c;
  c.set = kSmall;
  c.sensitivity = false;
  return c;
}

std::string base_path(const cal::CalibrationConfig& c, cal::SceneKind s) {
  return s == cal::SceneKind::Compression ? cal::compression_path(c) : cal::bending_path(c);
}

// What `icedem run <base> --set <run_overrides(p)> --set <extra>` reads.
io::RunConfig from_command_line(const cal::CalibrationConfig& c, const cal::DemForward& f,
                                cal::SceneKind s, const cal::Point& p,
                                const std::vector<std::string>& extra) {
  std::vector<std::string> sets = f.run_overrides(p);
  sets.insert(sets.end(), extra.begin(), extra.end());
  return io::load_config(base_path(c, s), sets);
}

void expect_same_configs(const cal::CalibrationConfig& c) {
  const cal::DemForward f = cal::make_forward(c);
  for (const cal::SceneKind s : cal::kSceneKinds)
    EXPECT_TRUE(f.config(s, kPoint) == from_command_line(c, f, s, kPoint, {}))
        << cal::scene_name(s);
  // Every kind of validation variant, as `icedem validate` prints and runs it.
  cal::ValidationOptions o;
  o.dt_fractions = {0.7, 0.85};
  o.speed_factors = {0.5, 3.3};
  o.diameter_factors = {0.8, 1.3};
  o.seeds = 2;
  const std::vector<cal::ValidationCase> cases = cal::validation_cases(o, f, kPoint);
  ASSERT_EQ(cases.size(), 8u);
  for (const cal::ValidationCase& k : cases) {
    EXPECT_TRUE(f.config(cal::SceneKind::Compression, kPoint, k.compression) ==
                from_command_line(c, f, cal::SceneKind::Compression, kPoint, k.overrides))
        << k.label;
    EXPECT_TRUE(f.config(cal::SceneKind::Bending, kPoint, k.bending) ==
                from_command_line(c, f, cal::SceneKind::Bending, kPoint, k.overrides))
        << k.label;
  }
  // A replica's time step with a realization's seed, and a fitted particle modulus.
  cal::SceneEdit task =
      cal::task_edit({kPoint, cal::SceneKind::Compression, 1, 2}, {0.75, 0.85}, 7);
  EXPECT_EQ(*task.dt_fraction, 0.85);
  EXPECT_EQ(*task.seed, 9u);
  task.E_GPa = 3.123456789;
  for (const cal::SceneKind s : cal::kSceneKinds)
    EXPECT_TRUE(f.config(s, kPoint, task) ==
                from_command_line(c, f, s, kPoint, cal::set_strings(task, s)))
        << cal::scene_name(s);
}

TEST(RunEdit, EveryTypedEditIsThePrintedSetLine) {
  expect_same_configs(small_config());
}

// With a resolution rule the diameter follows the section, whatever a variant writes into it,
// as the file reader resolves it.
TEST(RunEdit, AResolutionRuleReplacesAnEditedDiameterAsInAFile) {
  cal::CalibrationConfig c = small_config();
  c.spheres_across = 6;
  expect_same_configs(c);
}

// A point outside the bond ranges is refused with the message the reader gives an override.
TEST(RunEdit, ABadPointIsRefusedAsAnOverrideIs) {
  const cal::CalibrationConfig c = small_config();
  const cal::DemForward f = cal::make_forward(c);
  const cal::Point bad{0.5, 0.0, 0.1};
  std::string typed, text;
  try {
    f.config(cal::SceneKind::Bending, bad);
  } catch (const io::ConfigError& e) {
    typed = e.what();
  }
  try {
    toml::table t = io::read_toml_file(cal::bending_path(c));
    for (const std::string& o : c.set) io::apply_override(t, o, "--set");
    for (const std::string& o : cal::point_set_strings(bad))
      io::apply_override(t, o, "calibration point");
    io::parse_config(t, cal::bending_path(c));
  } catch (const io::ConfigError& e) {
    text = e.what();
  }
  EXPECT_FALSE(typed.empty());
  EXPECT_EQ(typed, text);
  EXPECT_NE(typed.find("material.sigma_s_MPa"), std::string::npos) << typed;
}

// The words after "icedem run " on each `reproduce` line of a report: the file, then the
// --set values.
std::vector<std::vector<std::string>> reproduce_lines(const std::string& report) {
  std::vector<std::vector<std::string>> out;
  std::istringstream lines(report);
  for (std::string line; std::getline(lines, line);) {
    const auto at = line.find("icedem run ");
    if (at == std::string::npos) continue;
    std::istringstream words(line.substr(at + 11));
    std::vector<std::string> v;
    for (std::string w; words >> w;)
      if (w != "--set") v.push_back(w);
    out.push_back(v);
  }
  return out;
}

// A one-point calibration's report: each printed reproduce line, run, gives the strengths the
// calibration's own evaluation gave, to the last bit.
TEST(RunEdit, AReproduceLineRunsTheCalibrationsOwnBits) {
  cal::CalibrationConfig c = small_config();
  c.dataset = "bohai-mean";
  c.max_evaluations = 1;
  c.start_evaluations = 1;
  const cal::CalibrationResult r = cal::calibrate(c, cal::make_forward(c), nullptr, false);
  ASSERT_TRUE(r.outcome.fit.strengths.ok) << r.outcome.fit.strengths.message;
  const auto lines = reproduce_lines(cal::result_report(r));
  ASSERT_EQ(lines.size(), 2u);
  const double expected[] = {r.outcome.fit.strengths.sigma_c_MPa,
                             r.outcome.fit.strengths.sigma_f_MPa};
  for (std::size_t k = 0; k < 2; ++k) {
    const io::RunConfig rc =
        io::load_config(lines[k].front(), {lines[k].begin() + 1, lines[k].end()});
    const dem::Result run = dem::simulate(rc.scene, rc.material, rc.run);
    ASSERT_EQ(run.status, dem::Status::Ok) << run.message;
    EXPECT_EQ(run.peak_stress / 1e6, expected[k]) << lines[k].front();
  }
}

}  // namespace
