// Calibration on the real DEM, on a small fast scene (compression at D = 40 mm, 32 particles; a
// 300 mm beam at D = 24 mm, 108 particles): the forward adapter, a twin experiment (forward-run
// known parameters, calibrate back, recover them), an unreachable target, journal resume after
// an interruption, and malformed calibration files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/dem/validate.h"
#include "calibrate/solvers/scaling_method.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/journal.h"
#include "dem/simulate.h"
#include "io/config.h"

namespace {

namespace fs = std::filesystem;

// The small scene, as --set overrides of both example files.
const std::vector<std::string> kSmall = {"compression.diameter_mm=40", "bending.diameter_mm=24",
                                         "bending.length_mm=300", "bending.span_mm=240",
                                         "bending.loading_speed_m_s=0.0125"};

// The twin's truth: the paper's alpha = 1, a mid-range friction.
const cal::Point kTruth{0.5, 0.5, 0.25};

cal::CalibrationConfig small_config() {
  cal::CalibrationConfig c;
  c.set = kSmall;
  c.sensitivity = false;
  return c;
}

cal::DemForward small_forward() {
  return cal::make_forward(small_config());
}

fs::path temp_dir() {
  const fs::path d =
      fs::temp_directory_path() / ("icedem_test_calibrate_dem_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// The truth's strengths, computed once.
const cal::Strengths& truth_strengths() {
  static const cal::Strengths s = small_forward()(kTruth, true, true);
  return s;
}

// scenes.section puts one rule in both bases, after scenes.set: a calibration cannot divide
// sigma_c and sigma_f by sections of different kinds.
TEST(DemForward, OneSectionRuleReachesBothScenes) {
  cal::CalibrationConfig c;
  c.set = {"compression.section=nominal", "bending.section=nominal"};
  c.section = "envelope";
  const std::string text = cal::make_forward(c).resolved_text();
  const std::string bending_base = text.substr(text.find("# bending base"));
  const std::string compression_base = text.substr(0, text.find("# bending base"));
  // Each base writes its own scene's table as used (the other one with defaults).
  EXPECT_EQ(toml::parse(compression_base).at_path("compression.section").value_or(std::string()),
            "envelope");
  EXPECT_EQ(toml::parse(bending_base).at_path("bending.section").value_or(std::string()),
            "envelope");
  c.section = "middle";
  EXPECT_THROW(c.validate(), io::ConfigError);
}

// scenes.spheres_across sets the resolution of both tests in one place, after scenes.set: D is
// each section's shorter side over N (compression 100 x 75 mm, bending 52 x 60 mm).
// constraint.fix = "auto" fixes alpha = 1 on the lattices and mu_b = 0 as soon as one test is a
// random packing; a constraint given explicitly is kept; the space follows.
TEST(CalibrationConfig, AutoConstraintFollowsThePacking) {
  cal::CalibrationConfig lattice = small_config();
  ASSERT_EQ(lattice.fix, cal::Fix::Auto);
  cal::resolve_constraint(lattice);
  EXPECT_EQ(lattice.fix, cal::Fix::Alpha);
  EXPECT_EQ(lattice.fix_value, 1.0);

  cal::CalibrationConfig random = small_config();
  random.set.push_back("bending.lattice=random");
  cal::resolve_constraint(random);
  EXPECT_EQ(random.fix, cal::Fix::MuB);
  EXPECT_EQ(random.fix_value, 0.0);
  const cal::ParameterSpace space = cal::make_space(random);
  EXPECT_EQ(space.free_names(), (std::vector<std::string>{"sigma_n_MPa", "alpha"}));

  cal::CalibrationConfig given = small_config();
  given.set.push_back("compression.lattice=random");
  given.fix = cal::Fix::Alpha, given.fix_value = 0.8;
  cal::resolve_constraint(given);
  EXPECT_EQ(given.fix, cal::Fix::Alpha);
  EXPECT_EQ(given.fix_value, 0.8);

  // Unresolved (a forward of the user's, no packing): the lattice default.
  cal::CalibrationConfig unresolved;
  EXPECT_EQ(cal::make_space(unresolved).free_names(),
            (std::vector<std::string>{"sigma_n_MPa", "mu_b"}));
}

TEST(DemForward, OneResolutionReachesBothScenes) {
  cal::CalibrationConfig c;
  c.set = {"compression.diameter_mm=30", "bending.diameter_mm=30"};
  c.spheres_across = 10;
  const cal::DemForward f = cal::make_forward(c);
  const cal::Point p{0.74, 0.37, 0.0};
  EXPECT_DOUBLE_EQ(
      std::get<dem::CompressionScene>(f.config(cal::SceneKind::Compression, p).scene).diameter,
      0.0075);
  EXPECT_DOUBLE_EQ(std::get<dem::BendingScene>(f.config(cal::SceneKind::Bending, p).scene).diameter,
                   0.0052);
  c.spheres_across = 1;
  EXPECT_THROW(c.validate(), io::ConfigError);
}

TEST(DemForward, RunsBothScenesDeterministicallyFromTwoThreads) {
  const cal::DemForward f = small_forward();
  const cal::Strengths& a = truth_strengths();
  ASSERT_TRUE(a.ok) << a.message;
  EXPECT_GT(a.sigma_c_MPa, 0.1);
  EXPECT_GT(a.sigma_f_MPa, 0.1);
  // Two calls side by side (four simulations at once) give the same numbers bit for bit.
  cal::Strengths b, c;
  std::thread t([&] { b = f(kTruth, true, true); });
  c = f(kTruth, true, true);
  t.join();
  EXPECT_EQ(b.sigma_c_MPa, a.sigma_c_MPa);
  EXPECT_EQ(c.sigma_f_MPa, a.sigma_f_MPa);
  // Only what is needed runs.
  const cal::Strengths only_c = f(kTruth, true, false);
  EXPECT_TRUE(only_c.ok);
  EXPECT_EQ(only_c.sigma_c_MPa, a.sigma_c_MPa);
  EXPECT_TRUE(std::isnan(only_c.sigma_f_MPa));
}

TEST(DemForward, RunOverridesReproduceTheRunFromTheExampleFiles) {
  const cal::DemForward f = small_forward();
  const std::vector<std::string> o = f.run_overrides(kTruth);
  // What `icedem run examples/compression.toml --set ...` would run.
  for (const char* scene : {"compression", "bending"}) {
    const std::string path = std::string(ICEDEM_SOURCE_DIR) + "/examples/" + scene + ".toml";
    const io::RunConfig c = io::load_config(path, o);
    EXPECT_EQ(c.material.sigma_n, 0.5e6);
    EXPECT_EQ(c.material.mu_b, 0.25);
    const dem::Result r = dem::simulate(c.scene, c.material, c.run);
    ASSERT_EQ(r.status, dem::Status::Ok) << r.message;
    const double expected = std::string(scene) == "compression" ? truth_strengths().sigma_c_MPa
                                                                : truth_strengths().sigma_f_MPa;
    EXPECT_EQ(r.peak_stress / 1e6, expected) << scene;
  }
}

TEST(DemForward, ReplicasAverageRunsAtTheListedTimeStepFractions) {
  const cal::DemForward one = small_forward();
  const cal::DemForward mean({cal::default_compression_path(), kSmall},
                             {cal::default_bending_path(), kSmall}, {0.75, 0.85});
  const cal::Strengths m = mean(kTruth, true, true);
  ASSERT_TRUE(m.ok) << m.message;
  const auto at = [&](cal::SceneKind scene, double dt) {
    cal::SceneEdit e;
    e.dt_fraction = dt;
    return one.run_scene(scene, kTruth, e).peak_stress_MPa;
  };
  const cal::SceneKind c = cal::SceneKind::Compression, b = cal::SceneKind::Bending;
  EXPECT_DOUBLE_EQ(m.sigma_c_MPa, at(c, 0.75) / 2 + at(c, 0.85) / 2);
  EXPECT_DOUBLE_EQ(m.sigma_f_MPa, at(b, 0.75) / 2 + at(b, 0.85) / 2);
}

TEST(DemForward, AFailedRunIsARejectedPointWithTheSceneNamed) {
  std::vector<std::string> o = kSmall;
  o.push_back("run.max_steps=20");  // the stop rule cannot fire: NoPeak
  const cal::DemForward f({cal::default_compression_path(), o}, {cal::default_bending_path(), o});
  const cal::Strengths s = f(kTruth, true, true);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("compression"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("bending"), std::string::npos) << s.message;
  // A bending file given as the compression base is refused before any run.
  EXPECT_THROW(
      cal::DemForward({cal::default_bending_path(), {}}, {cal::default_bending_path(), {}}),
      io::ConfigError);
}

// A bending run whose beam slid off the loading cylinder (dem::Result::warning) completed, but
// its peak is not a strength: the point is rejected like a failed run. The b30 beam at
// sigma_b = 2 MPa without tool friction (tests/test_hard_cases.cpp, LostToolContactIsFlagged)
// does it.
TEST(DemForward, ARunThatLostToolContactIsARejectedPoint) {
  const std::vector<std::string> b30 = {
      "bending.diameter_mm=30", "bending.length_mm=250",
      "bending.span_mm=200",    "bending.stacking=\"height\"",
      "material.mu_wall=0",     "bending.loading_speed_scaling=\"none\"",
      "run.max_steps=100000"};
  const cal::DemForward f({cal::default_compression_path(), kSmall},
                          {cal::default_bending_path(), b30});
  const cal::Strengths s = f(cal::Point{2.0, 2.0, 0.0}, false, true);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("lost contact"), std::string::npos) << s.message;
}

TEST(Twin, ScalingRecoversKnownParameters) {
  cal::CalibrationConfig c = small_config();
  c.sigma_c_MPa = truth_strengths().sigma_c_MPa;
  c.sigma_f_MPa = truth_strengths().sigma_f_MPa;
  c.method = cal::Method::Scaling;
  const cal::CalibrationOutcome r = cal::run_calibration(c, small_forward(), nullptr);
  ASSERT_TRUE(r.feasible) << cal::to_string(r.status) << ": " << r.reason;
  EXPECT_LE(r.evaluations, 12);
  // The staircase of a small lattice allows more than one point within 1 %: the recovered
  // parameters are close to the truth, not equal.
  EXPECT_NEAR(r.fit.point.sigma_n_MPa, kTruth.sigma_n_MPa, 0.05 * kTruth.sigma_n_MPa);
  EXPECT_NEAR(r.fit.point.mu_b, kTruth.mu_b, 0.05);
  EXPECT_DOUBLE_EQ(r.fit.point.alpha(), 1.0);
  for (double e : r.fit.residuals) EXPECT_LT(std::abs(e), c.rel_tolerance);
  std::printf(
      "[ twin     ] scaling: %d forward pairs, sigma_n %.4g MPa (truth 0.5), mu_b %.4g (truth "
      "0.25)\n",
      r.evaluations, r.fit.point.sigma_n_MPa, r.fit.point.mu_b);
}

TEST(Twin, OptimiserFromThePhysicsStartRecoversThem) {
  cal::CalibrationConfig c = small_config();
  c.sigma_c_MPa = truth_strengths().sigma_c_MPa;
  c.sigma_f_MPa = truth_strengths().sigma_f_MPa;
  c.method = cal::Method::CeresSurrogate;
  c.start = cal::StartRule::Scaling;
  c.max_evaluations = 20;
  const cal::CalibrationOutcome r = cal::run_calibration(c, small_forward(), nullptr);
  ASSERT_TRUE(r.feasible) << cal::to_string(r.status) << ": " << r.reason;
  EXPECT_EQ(r.start_evaluations, std::min(c.start_evaluations, r.evaluations));
  EXPECT_NEAR(r.fit.point.sigma_n_MPa, kTruth.sigma_n_MPa, 0.05 * kTruth.sigma_n_MPa);
  EXPECT_NEAR(r.fit.point.mu_b, kTruth.mu_b, 0.05);
  std::printf("[ twin     ] ceres-surrogate after a %d-point scaling start: %d forward pairs\n",
              r.start_evaluations, r.evaluations);
}

TEST(Unreachable, RatioBelowTheModelsMinimumIsReportedWithTheNearestPoint) {
  cal::CalibrationConfig c = small_config();
  // The ratio at mu_b = 0 is about 1; half of it is out of reach for any mu_b >= 0.
  c.sigma_c_MPa = 0.5 * truth_strengths().sigma_f_MPa;
  c.sigma_f_MPa = truth_strengths().sigma_f_MPa;
  c.method = cal::Method::Scaling;
  const cal::CalibrationOutcome r = cal::run_calibration(c, small_forward(), nullptr);
  EXPECT_FALSE(r.feasible);
  EXPECT_FALSE(r.reachable);
  EXPECT_EQ(r.status, cal::Verdict::Unreachable) << r.reason;
  EXPECT_NE(r.reason.find("out of reach"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("lower"), std::string::npos) << r.reason;
  // The nearest reachable point: mu_b at its lower bound, sigma_n splitting the two errors.
  EXPECT_EQ(r.fit.point.mu_b, 0.0);
  ASSERT_EQ(r.fit.residuals.size(), 2u);
  EXPECT_GT(r.fit.residuals[0], 0.2);
  EXPECT_LT(r.fit.residuals[1], -0.2);
  EXPECT_LE(r.evaluations, 10);
}

TEST(Journal, ResumeAfterAnInterruptionRepeatsNoEvaluation) {
  const fs::path dir = temp_dir();
  const std::string path = (dir / "resume.h5").string();
  cal::CalibrationConfig c = small_config();
  c.sigma_c_MPa = truth_strengths().sigma_c_MPa;
  c.sigma_f_MPa = truth_strengths().sigma_f_MPa;
  const cal::DemForward f = small_forward();
  const std::string problem = cal::problem_text(c, f);
  const std::string fp = cal::fingerprint_of(problem);
  const cal::ParameterSpace space = cal::make_space(c);
  const cal::Targets targets = cal::make_targets(c);

  // "Interrupted": a budget of two points.
  c.max_evaluations = 2;
  {
    cal::JournalFile j(path, space, targets, fp, {{"problem", problem}}, /*restart=*/true);
    const cal::CalibrationOutcome r = cal::run_calibration(c, f, &j);
    EXPECT_FALSE(r.feasible);
    EXPECT_EQ(r.evaluations, 2);
    EXPECT_EQ(j.rows(), 2u);
  }
  // Resumed with the full budget: the journalled two are reused, not rerun.
  c.max_evaluations = 20;
  {
    cal::JournalFile j(path, space, targets, fp, {{"problem", problem}}, /*restart=*/false);
    const std::vector<cal::Evaluation> journalled = j.evaluations();
    ASSERT_EQ(journalled.size(), 2u);
    const cal::CalibrationOutcome r = cal::run_calibration(c, f, &j);
    EXPECT_TRUE(r.feasible) << r.reason;
    EXPECT_EQ(r.reused, 2);
    const std::vector<cal::Evaluation> all = j.evaluations();
    EXPECT_EQ(static_cast<int>(all.size()), 2 + r.evaluations);
    std::set<std::tuple<double, double, double>> distinct;
    for (const cal::Evaluation& e : all)
      EXPECT_TRUE(distinct.insert({e.point.sigma_n_MPa, e.point.sigma_s_MPa, e.point.mu_b}).second)
          << "evaluation #" << e.index << " repeated";
    // Indices continue from the interrupted run; rows read back bit for bit.
    EXPECT_EQ(all[2].index, 2);
    EXPECT_EQ(all[0].point, journalled[0].point);
    EXPECT_EQ(all[0].unit, journalled[0].unit);
  }
  // Another problem's journal is refused (opened once the first is closed: an open journal is
  // locked against a second opener).
  cal::CalibrationConfig other = c;
  other.sigma_c_MPa *= 1.1;
  EXPECT_THROW(cal::JournalFile(path, space, cal::make_targets(other),
                                cal::fingerprint_of(cal::problem_text(other, f)), {}, false),
               io::TableMismatch);
  fs::remove_all(dir);
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

TEST(CalibrationFile, MalformedFilesNameFileAndKey) {
  const fs::path dir = temp_dir();
  auto error_of = [&](const std::string& text) {
    const fs::path p = dir / "bad.toml";
    write(p, text);
    try {
      cal::load_calibration(p.string());
    } catch (const io::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
      return e.key + " | " + e.what();
    }
    return std::string("no error");
  };
  std::string e = error_of("[targets]\nsigma_c = 2.5\n");
  EXPECT_NE(e.find("targets.sigma_c"), std::string::npos) << e;
  EXPECT_NE(e.find("sigma_c_MPa"), std::string::npos) << e;  // the suggestion
  e = error_of("[method]\nname = \"newton\"\n");
  EXPECT_NE(e.find("method.name"), std::string::npos) << e;
  EXPECT_NE(e.find("newton"), std::string::npos) << e;
  e = error_of("[targets]\nsigma_f_MPa = \"one\"\n");
  EXPECT_NE(e.find("targets.sigma_f_MPa"), std::string::npos) << e;
  EXPECT_NE(e.find("expected a number"), std::string::npos) << e;
  e = error_of("[parameters.mu_b]\nlower = 0.5\nupper = 0.2\n");
  EXPECT_NE(e.find("parameters.mu_b.upper"), std::string::npos) << e;
  e = error_of("[constraint]\nfix = \"sigma_n\"\n");
  EXPECT_NE(e.find("constraint.fix"), std::string::npos) << e;
  e = error_of("[targets]\ndataset = \"baltic\"\n");
  EXPECT_NE(e.find("targets.dataset"), std::string::npos) << e;
  e = error_of("[targets\n");
  EXPECT_NE(e.find("syntax"), std::string::npos) << e;
  // The example file reads, and to_toml round-trips every key.
  const cal::CalibrationConfig ex =
      cal::load_calibration(std::string(ICEDEM_SOURCE_DIR) + "/examples/calibrate.toml");
  const fs::path p = dir / "roundtrip.toml";
  write(p, cal::to_toml(ex));
  const cal::CalibrationConfig back = cal::load_calibration(p.string());
  EXPECT_EQ(cal::to_toml(back), cal::to_toml(ex));
  fs::remove_all(dir);
}

// The seeded validation's jitter has one default, whichever way it is reached: the built-in
// calibration defaults (what calibrate writes into result_toml, which validate reads back),
// ValidationOptions, and examples/calibrate.toml. (A jitter of 0.005 D instead of 0.0005 lowers
// sigma_c by ~40 % at the Bohai mean fit, so a mismatch would change every seeded validation.)
TEST(CalibrationFile, SeedJitterDefaultIsTheSameEverywhere) {
  const cal::CalibrationConfig defaults;
  EXPECT_EQ(defaults.position_jitter, cal::ValidationOptions{}.position_jitter);
  const cal::CalibrationConfig ex =
      cal::load_calibration(std::string(ICEDEM_SOURCE_DIR) + "/examples/calibrate.toml");
  EXPECT_EQ(ex.position_jitter, defaults.position_jitter);
}

TEST(Identifiability, ThreeFreeParametersAreRefusedBeforeAnyRun) {
  cal::CalibrationConfig c = small_config();
  c.dataset = "bohai-mean";
  c.fix = cal::Fix::None;
  const cal::CalibrationOutcome r = cal::run_calibration(c, small_forward(), nullptr);
  EXPECT_EQ(r.status, cal::Verdict::NotIdentifiable);
  EXPECT_FALSE(r.identifiable);
  EXPECT_EQ(r.evaluations, 0);
  EXPECT_NE(r.reason.find("NOT IDENTIFIABLE"), std::string::npos) << r.reason;
}

}  // namespace
