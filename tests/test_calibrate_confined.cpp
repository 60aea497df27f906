// Three targets, no constraint (docs/calibration.md 1): the confined prism's axial strength as a
// third target beside sigma_c and sigma_f, on small fast scenes (compression and confined prism at
// D = 40 mm, 32 particles; a 300 mm beam at D = 24 mm). A twin experiment (forward-run a known
// sigma_n^b, alpha, mu_b, calibrate back with nothing fixed), the two-target problem left as it
// was (same strengths, journal columns and fingerprint text), the command line refusing a bad
// --sigma-confined or --confined by name, and what models two strengths only (the scaling method)
// refusing a third.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/journal.h"
#include "tests/cli.h"
#include "tests/small_scenes.h"

namespace {

namespace fs = std::filesystem;

// The small scene (compression.* reaches the confined prism too: it is a compression scene).
const std::vector<std::string>& kSmall = small_scenes::kLattice;

// The twin's truth: inside the default bounds, away from alpha = 1 and mu_b = 0 (the two
// constraints), so that neither could have found it.
const cal::Point kTruth{0.5, 0.5 * 0.7, 0.3};

cal::CalibrationConfig small_config() {
  cal::CalibrationConfig c;
  c.set = kSmall;
  return c;
}

// The three strengths at the truth, computed once.
const cal::Strengths& truth() {
  static const cal::Strengths s = [] {
    cal::CalibrationConfig c = small_config();
    c.sigma_confined_MPa = 1;  // any target: the forward then has the confined scene
    return cal::make_forward(c)(kTruth, true, true);
  }();
  return s;
}

// The confined scene runs beside the two others and changes neither: sigma_c and sigma_f are the
// two-target forward's bit for bit, and the confined prism is stronger than the unconfined one
// (the side stress sigma_2 = 0.25 sigma_1 presses the bonds together, docs/model.md 5.8).
TEST(ConfinedTarget, ForwardAddsTheThirdStrengthAndKeepsTheOthers) {
  const cal::DemForward two = cal::make_forward(small_config());
  EXPECT_FALSE(two.has_confined());
  const cal::Strengths s2 = two(kTruth, true, true);
  ASSERT_TRUE(s2.ok && truth().ok) << s2.message << truth().message;
  EXPECT_TRUE(std::isnan(s2.sigma_confined_MPa));
  EXPECT_EQ(truth().sigma_c_MPa, s2.sigma_c_MPa);
  EXPECT_EQ(truth().sigma_f_MPa, s2.sigma_f_MPa);
  EXPECT_GT(truth().sigma_confined_MPa, s2.sigma_c_MPa);
}

// A two-target problem's journal has no confined column and its fingerprint text no confined
// line or base, so a journal written before the third target resumes as before.
TEST(ConfinedTarget, TwoTargetJournalAndFingerprintAreUnchanged) {
  cal::CalibrationConfig c = small_config();
  c.sigma_c_MPa = 1, c.sigma_f_MPa = 0.5;
  const cal::Targets t = cal::make_targets(c);
  const std::string text = cal::problem_text(c, cal::make_forward(c));
  EXPECT_EQ(text.find("confined"), std::string::npos) << text;
  const io::TableSpec spec = cal::JournalFile::spec(cal::make_space(c), t, "f", {});
  for (const io::Column& col : spec.columns)
    EXPECT_EQ(col.name.find("confined"), std::string::npos) << col.name;
  c.sigma_confined_MPa = 2;
  const io::TableSpec three =
      cal::JournalFile::spec(cal::make_space(c), cal::make_targets(c), "f", {});
  std::vector<std::string> added;  // the third target's columns, and alpha's now it is free
  for (const io::Column& col : three.columns)
    if (std::none_of(spec.columns.begin(), spec.columns.end(),
                     [&](const io::Column& old) { return old.name == col.name; }))
      added.push_back(col.name);
  EXPECT_EQ(added,
            (std::vector<std::string>{"u_alpha", "sigma_confined_MPa", "sigma_confined_sem_MPa",
                                      "sigma_confined_cv", "r_sigma_confined"}));
  EXPECT_NE(cal::problem_text(c, cal::make_forward(c)).find("# confined base"), std::string::npos);
}

// The twin: the three strengths of a known point, calibrated with constraint none (what "auto"
// becomes with a confined target) and the default three-target method. The problem is
// identifiable (rank 3) and every target is matched within the tolerance. The point itself is
// not checked: on this 32-particle lattice the strengths are a staircase in the parameters
// (docs/model.md 5.4) and more than one point matches all three within 1 % (docs/calibration.md
// 1), so a recovered point would measure the staircase, not the calibration.
TEST(ConfinedTarget, ThreeTargetsAreMatchedWithNothingFixedAndAFullRankJacobian) {
  cal::CalibrationConfig c = small_config();
  c.sigma_c_MPa = truth().sigma_c_MPa;
  c.sigma_f_MPa = truth().sigma_f_MPa;
  c.sigma_confined_MPa = truth().sigma_confined_MPa;
  c.max_evaluations = 40;
  const cal::CalibrationOutcome r = cal::run_calibration(c, cal::make_forward(c), nullptr);
  ASSERT_TRUE(r.identifiable) << r.fit.identifiability;
  EXPECT_EQ(r.fit.free_names.size(), 3u);
  EXPECT_NE(r.fit.identifiability.find("rank 3 of 3"), std::string::npos) << r.fit.identifiability;
  ASSERT_TRUE(r.feasible) << cal::to_string(r.status) << ": " << r.reason;
  EXPECT_EQ(cal::to_string(r.method), cal::method_defaults::kThreeTargetMethod);
  ASSERT_EQ(r.fit.residuals.size(), 3u);
  for (double e : r.fit.residuals) EXPECT_LT(std::abs(e), c.rel_tolerance);
  ASSERT_EQ(r.fit.singular_values.size(), 3);
  // Full rank and not nearly deficient: the threshold of the identifiability report.
  EXPECT_LT(r.fit.condition_number, 1e4);
  std::printf(
      "[ twin     ] three targets: %d forward points, sigma_n %.4g, alpha %.4g, mu_b %.4g "
      "(truth 0.5, 0.7, 0.3), singular values %.3g %.3g %.3g\n",
      r.evaluations, r.fit.point.sigma_n_MPa, r.fit.point.alpha(), r.fit.point.mu_b,
      r.fit.singular_values(0), r.fit.singular_values(1), r.fit.singular_values(2));
}

// The scaling method matches sigma_c and sigma_f only: asked for by name with a confined target
// and a constraint, it is refused rather than dropping the third target.
TEST(ConfinedTarget, TheScalingMethodRefusesAThirdTarget) {
  cal::CalibrationConfig c = small_config();
  c.sigma_c_MPa = 1, c.sigma_f_MPa = 0.5, c.sigma_confined_MPa = 2;
  c.fix = cal::Fix::Alpha;
  EXPECT_THROW(cal::run_calibration(c, cal::make_forward(c), nullptr), io::ConfigError);
}

cli::Output icedem(const std::string& args) {
  return cli::icedem(args, cli::temp_dir("test_calibrate_confined"));
}

// Bad input on the command line: exit 2, the flag named, nothing run.
TEST(ConfinedTarget, BadFlagsAreRefusedByName) {
  const std::string base = "calibrate --sigma-c 1 --sigma-f 0.5 --out '' --quiet";
  for (const char* v : {"-1", "0", "abc"}) {
    const cli::Output o = icedem(base + " --sigma-confined " + v);
    EXPECT_EQ(o.code, 2) << v << ": " << o.err;
    EXPECT_NE(o.err.find("--sigma-confined"), std::string::npos) << o.err;
  }
  const std::string bending = std::string(ICEDEM_SOURCE_DIR) + "/examples/bending.toml";
  const std::string prism = std::string(ICEDEM_SOURCE_DIR) + "/examples/compression.toml";
  for (const std::string& file : {bending, prism, std::string("no_such_file.toml")}) {
    const cli::Output o = icedem(base + " --sigma-confined 2 --confined " + file);
    EXPECT_EQ(o.code, 2) << file << ": " << o.err;
    EXPECT_NE(o.err.find("--confined"), std::string::npos) << o.err;
  }
  const cli::Output o = icedem(base + " --confined " + prism);  // no confined target
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_NE(o.err.find("--confined"), std::string::npos) << o.err;
}

// invert takes its targets from the pairs table (a sigma_confined_MPa column, see
// tests/test_three_targets.cpp): a confined target in its calibration file is refused by name
// rather than dropped.
TEST(ConfinedTarget, InvertRefusesAConfinedTargetInItsCalibrationFile) {
  const fs::path file = cli::temp_dir("test_calibrate_confined") / "confined_target.toml";
  std::ofstream(file) << "[targets]\nsigma_confined_MPa = 2.0\n";
  const cli::Output inv = icedem("invert " + std::string(ICEDEM_SOURCE_DIR) +
                                 "/examples/pairs.csv --quiet --calibration " + file.string());
  EXPECT_EQ(inv.code, 2) << inv.err;
  EXPECT_NE(inv.err.find("targets.sigma_confined_MPa"), std::string::npos) << inv.err;
}

}  // namespace
