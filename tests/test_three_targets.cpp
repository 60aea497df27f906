// Three targets beyond the point fit (docs/model.md 5.8): realization ensembles that run the
// confined prism on every seed and carry its standard error into the objective's noise, the
// posterior with the confined likelihood term, and `icedem invert` rows that give a confined
// strength. Small scenes only: a tiny random packing (48 x 48 x 72 mm at D = 12 mm) for the
// ensembles, the small lattice of tests/test_calibrate_confined.cpp for the rest.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/dem/ensemble.h"
#include "calibrate/dem/validate.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/calibration_posterior.h"
#include "calibrate/workflow/invert.h"
#include "calibrate/workflow/invert_confined.h"
#include "tests/cli.h"
#include "tests/small_scenes.h"

namespace {

// A random compression sample (the confined prism with it) and a jittered lattice beam: every
// scene draws its sample by seed; the small lattice of the three-target twin.
const std::vector<std::string>& kTinyRandom = small_scenes::kTinyRandom;
const std::vector<std::string>& kSmall = small_scenes::kLattice;

const cal::Point kPoint{0.5, 0.5 * 0.7, 0.3};

cal::CalibrationConfig three_target_config(const std::vector<std::string>& set, int realizations) {
  cal::CalibrationConfig c;
  c.set = set;
  c.realizations = realizations;
  c.sigma_confined_MPa = 1;  // any target: the forward then has the confined scene
  return c;
}

// An ensemble of three seeds runs the confined prism on each: its strength is the mean of those
// single runs and its standard error theirs, exactly; the objective's noise for the confined
// residual is then 2 sem w / target, as for the other two.
TEST(ThreeTargetEnsemble, CarriesTheConfinedStandardErrorIntoTheNoise) {
  cal::CalibrationConfig c = three_target_config(kTinyRandom, 3);
  const cal::DemForward ensemble = cal::make_forward(c);
  const cal::Strengths s = ensemble(kPoint, true, true);
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_EQ(s.realizations, 3);
  const cal::DemForward single = cal::make_forward(three_target_config(kTinyRandom, 1));
  std::vector<double> v;
  for (std::uint64_t k = 0; k < 3; ++k) {
    cal::SceneEdit e;
    e.seed = single.base_seed(cal::SceneKind::Confined) + k;
    v.push_back(single.run_scene(cal::SceneKind::Confined, kPoint, e).peak_stress_MPa);
  }
  const cal::EnsembleStats st = cal::ensemble_stats(v);
  EXPECT_GT(st.sd, 0);  // the seeds are different samples
  EXPECT_EQ(s.sigma_confined_MPa, st.mean);
  EXPECT_EQ(s.sigma_confined_sem_MPa, st.sem);
  EXPECT_EQ(s.sigma_confined_cv, st.cv);

  cal::Targets t;
  t.sigma_c_MPa = 1, t.sigma_f_MPa = 0.5, t.sigma_confined_MPa = 2, t.w_confined = 1.5;
  const std::vector<double> noise = cal::residual_noise(t, s);
  ASSERT_EQ(noise.size(), 3u);
  EXPECT_DOUBLE_EQ(noise[2], 2 * st.sem * 1.5 / 2);
  EXPECT_GT(noise[0], 0);
  EXPECT_GT(noise[1], 0);
}

// A three-target calibration of an ensemble runs: every point it visits ran the three scenes on
// every seed and knows the noise of each residual; the fit is the ensembles' mean.
TEST(ThreeTargetEnsemble, TheFitRunsOnEnsembleMeans) {
  cal::CalibrationConfig c = three_target_config(kTinyRandom, 2);
  const cal::Strengths at = cal::make_forward(c)(kPoint, true, true);
  ASSERT_TRUE(at.ok) << at.message;
  c.sigma_c_MPa = at.sigma_c_MPa * 1.05;
  c.sigma_f_MPa = at.sigma_f_MPa * 0.95;
  c.sigma_confined_MPa = at.sigma_confined_MPa;
  c.max_evaluations = 6;
  const cal::CalibrationOutcome r = cal::run_calibration(c, cal::make_forward(c), nullptr);
  ASSERT_FALSE(r.history.empty());
  EXPECT_EQ(r.fit.free_names.size(), 3u);
  int ok = 0;
  for (const cal::Evaluation& e : r.history) {
    if (!e.ok) continue;
    ++ok;
    EXPECT_EQ(e.strengths.realizations, 2);
    EXPECT_TRUE(std::isfinite(e.strengths.sigma_confined_sem_MPa));
    ASSERT_EQ(e.noise.size(), 3u);
    EXPECT_GT(e.noise[2], 0);
  }
  EXPECT_GT(ok, 0);
  ASSERT_EQ(r.fit.residuals.size(), 3u);
}

// The posterior with three targets on the small lattice, around the point whose strengths are
// the targets: the likelihood has the confined term (three sds, in targets order), the surrogate
// models log sigma_confined, and the predictive check's confined median lies within the
// likelihood's 95 % band of its target.
TEST(ThreeTargetPosterior, RunsWithTheConfinedLikelihoodTerm) {
  cal::CalibrationConfig c = three_target_config(kSmall, 1);
  const cal::Strengths truth = cal::make_forward(c)(kPoint, true, true);
  ASSERT_TRUE(truth.ok) << truth.message;
  c.sigma_c_MPa = truth.sigma_c_MPa;
  c.sigma_f_MPa = truth.sigma_f_MPa;
  c.sigma_confined_MPa = truth.sigma_confined_MPa;
  c.scatter = 0.05;
  c.posterior_iterations = 1, c.posterior_batch = 4, c.posterior_predictive = 4;
  c.posterior_samples = 4000;
  cal::resolve_constraint(c, cal::make_forward(c));
  ASSERT_EQ(c.fix, cal::Fix::None);
  cal::CalibrationOutcome fit;  // around the point the strengths came from, as after a fit
  fit.fit.point = kPoint;
  fit.fit.strengths = truth;
  fit.fit.parameters = {{"sigma_n_MPa", kPoint.sigma_n_MPa}};
  const cal::CalibrationPosterior p = cal::run_posterior(c, cal::make_forward(c), fit, nullptr);
  EXPECT_EQ(p.free.size(), 3u);
  ASSERT_EQ(p.result.sd.size(), 3u);
  for (double sd : p.result.sd) EXPECT_GE(sd, 0.05);  // the target's scatter at least
  EXPECT_GT(p.result.surrogate.rms()(2) + p.result.surrogate.noise()(2), 0);
  const cal::Quantiles& q = p.result.predictive.sigma_confined;
  ASSERT_TRUE(std::isfinite(q.q50));
  const double band = std::exp(1.96 * 3 * 0.05);  // three scatters: model and surrogate add
  EXPECT_LT(q.q50, truth.sigma_confined_MPa * band);
  EXPECT_GT(q.q50, truth.sigma_confined_MPa / band);
  const io::Json j = cal::posterior_json(p);
  const std::string text = j.str();
  EXPECT_NE(text.find("\"log sigma_confined\""), std::string::npos) << text;
  EXPECT_NE(text.find("\"unit_principal\""), std::string::npos) << text;
}

// The pairs table's confined column is read as strictly as the others: a value out of the
// targets' range or not a number names the file, the column and the line; an empty cell, or a
// table without the column, is no confined target.
TEST(ThreeTargetInvert, TheConfinedColumnIsReadStrictly) {
  namespace fs = std::filesystem;
  const fs::path path = fs::temp_directory_path() / "icedem_test_three_targets_pairs.csv";
  auto read = [&](const std::string& text) {
    std::ofstream(path) << text;
    return cal::read_pairs_csv(path.string());
  };
  const std::vector<cal::MeasuredPair> ok =
      read("id,sigma_c_MPa,sigma_f_MPa,sigma_confined_MPa\na,2.5,1.0,4.0\nb,2.5,1.0,\nc,2.5,1.0\n");
  ASSERT_EQ(ok.size(), 3u);
  EXPECT_EQ(ok[0].sigma_confined_MPa, 4.0);
  EXPECT_FALSE(ok[1].confined());
  EXPECT_FALSE(ok[2].confined());
  EXPECT_FALSE(read("sigma_c_MPa,sigma_f_MPa\n2.5,1.0\n")[0].confined());
  for (const char* bad : {"0", "-1", "2000", "abc", "nan"}) {
    try {
      read(std::string("sigma_c_MPa,sigma_f_MPa,sigma_confined_MPa\n2.5,1.0,") + bad + "\n");
      ADD_FAILURE() << bad << " was accepted";
    } catch (const io::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("sigma_confined_MPa"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
    }
  }
  fs::remove(path);
}

// Two rows on the small lattice: one with a confined strength (the twin's three strengths) is
// calibrated with three targets, nothing fixed, and meets all three; the other goes the table
// path under alpha = 1 and gets the row invert() gives it on a forward without the confined
// prism, bit for bit (the confined runs beside it change neither sigma_c nor sigma_f).
TEST(ThreeTargetInvert, AConfinedRowIsCalibratedWithThreeTargetsBesideATableRow) {
  cal::CalibrationConfig c = three_target_config(kSmall, 1);
  const cal::DemForward forward = cal::make_forward(c);
  const cal::Strengths truth = forward(kPoint, true, true);
  const cal::Strengths other = forward({0.6, 0.6, 0.2}, true, true);
  ASSERT_TRUE(truth.ok && other.ok) << truth.message << other.message;
  c.sigma_confined_MPa = 0;  // invert's targets come from the rows
  c.fix = cal::Fix::Alpha, c.fix_value = 1.0;
  c.max_evaluations = 40;
  std::vector<cal::MeasuredPair> pairs(2);
  pairs[0] = {"three", truth.sigma_c_MPa, truth.sigma_f_MPa, truth.sigma_confined_MPa, 2};
  pairs[1] = {"two", other.sigma_c_MPa, other.sigma_f_MPa, cal::kNaN, 3};
  cal::InvertOptions o;
  o.shape = cal::Param::MuB, o.fixed_value = 1.0, o.lower = 0, o.upper = 0.6;
  o.table_points = 4;
  const cal::InvertReport rep = cal::invert_rows(c, forward, pairs, o);
  ASSERT_EQ(rep.rows.size(), 2u);

  const cal::InvertRow& three = rep.rows[0];
  EXPECT_TRUE(three.three_targets);
  EXPECT_EQ(three.pair.id, "three");
  ASSERT_TRUE(three.feasible) << three.reason;
  for (double e : {three.err_c, three.err_f, three.err_confined})
    EXPECT_LT(std::abs(e), c.rel_tolerance);

  const cal::InvertRow& two = rep.rows[1];
  EXPECT_FALSE(two.three_targets);
  cal::CalibrationConfig plain = c;
  const cal::InvertReport alone = cal::invert(cal::make_forward(plain).forward(), {pairs[1]}, o);
  ASSERT_EQ(alone.rows.size(), 1u);
  EXPECT_EQ(two.point, alone.rows[0].point);
  EXPECT_EQ(two.achieved.sigma_c_MPa, alone.rows[0].achieved.sigma_c_MPa);
  EXPECT_EQ(two.achieved.sigma_f_MPa, alone.rows[0].achieved.sigma_f_MPa);
  EXPECT_EQ(two.feasible, alone.rows[0].feasible);
  EXPECT_EQ(rep.evaluations, alone.evaluations + three.checks);

  const std::string csv = cal::fitted_csv(rep);
  EXPECT_NE(csv.find(",err_sigma_confined,three_targets\n"), std::string::npos) << csv;
  EXPECT_EQ(cal::fitted_csv(alone).find("confined"), std::string::npos);
  EXPECT_NE(cal::invert_json(rep, o, "").str().find("\"three_targets\""), std::string::npos);
}

// The command line: a table with a confined row and a plain one runs (exit 0, the confined row's
// JSON keys), and the same command with its journal again reuses every forward run (the
// confined strengths kept in the journal's columns) and prints the same rows; with --posterior
// the three-target row's posterior has three free parameters and the plain row's two.
TEST(ThreeTargetInvert, TheCommandRunsAndResumesFromItsJournal) {
  namespace fs = std::filesystem;
  const fs::path dir = cli::temp_dir("test_three_targets");
  cal::CalibrationConfig c = three_target_config(kSmall, 1);
  const cal::Strengths truth = cal::make_forward(c)(kPoint, true, true);
  ASSERT_TRUE(truth.ok) << truth.message;
  std::ofstream(dir / "pairs.csv") << "id,sigma_c_MPa,sigma_f_MPa,sigma_confined_MPa\n"
                                   << "three," << truth.sigma_c_MPa << "," << truth.sigma_f_MPa
                                   << "," << truth.sigma_confined_MPa << "\ntwo,1.6,0.7,\n";
  std::ofstream(dir / "budget.toml") << "[method]\nmax_evaluations = 40\n";
  std::string sets;
  for (const std::string& s : kSmall) sets += " --set " + s;
  const std::string cmd =
      "invert pairs.csv --constraint alpha=1 --range 0,0.6 --table-points 4 "
      "--calibration budget.toml --json" +
      sets;
  const cli::Output first = cli::icedem(cmd + " --journal j.h5 --restart", dir, dir);
  ASSERT_EQ(first.code, 0) << first.err;
  EXPECT_NE(first.out.find("\"three_targets\": true"), std::string::npos) << first.out;
  const cli::Output again = cli::icedem(cmd + " --journal j.h5", dir, dir);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.err.find(", 0 run ("), std::string::npos) << again.err;
  auto rows = [](const std::string& json) { return json.substr(json.find("\"rows\"")); };
  EXPECT_EQ(rows(again.out), rows(first.out));
  // With --posterior each row has its own: the three-target row's over three free parameters.
  std::ofstream(dir / "budget.toml") << "[method]\nmax_evaluations = 40\n[posterior]\n"
                                        "iterations = 1\nbatch = 4\npredictive = 2\n"
                                        "samples = 2000\n";
  const cli::Output post = cli::icedem(cmd + " --posterior", dir, dir);
  ASSERT_EQ(post.code, 0) << post.err;
  const std::string three = post.out.substr(0, post.out.find("\"id\": \"two\""));
  const std::string two = post.out.substr(post.out.find("\"id\": \"two\""));
  EXPECT_NE(three.find("\"free\": [\"sigma_n_MPa\", \"alpha\", \"mu_b\"]"), std::string::npos)
      << three;
  EXPECT_NE(three.find("\"log sigma_confined\""), std::string::npos) << three;
  EXPECT_NE(two.find("\"free\": [\"sigma_n_MPa\", \"mu_b\"]"), std::string::npos) << two;
}

// The fresh-seed check of a three-target fit judges the confined prism as it judges the other
// two: at the fit's own seeds with its strengths as targets it agrees with error 0 and the
// allowance max(3 %, 2 sem / target); a confined target 10 sems away alone makes it disagree.
// The JSON gives the error and the allowance under relative_error and allowed.
TEST(ThreeTargetFreshSeeds, JudgeTheConfinedStrength) {
  const cal::DemForward fit = cal::make_forward(three_target_config(kTinyRandom, 2));
  const cal::Strengths own = fit(kPoint, true, true);
  ASSERT_TRUE(own.ok) << own.message;
  ASSERT_GT(own.sigma_confined_sem_MPa, 0);
  cal::Targets t;
  t.sigma_c_MPa = own.sigma_c_MPa, t.sigma_f_MPa = own.sigma_f_MPa;
  t.sigma_confined_MPa = own.sigma_confined_MPa;
  const cal::FreshSeedCheck same = cal::fresh_seed_check(fit, kPoint, t, 2, 0);
  EXPECT_EQ(same.strengths.sigma_confined_MPa, own.sigma_confined_MPa);
  EXPECT_EQ(same.err_confined, 0);
  EXPECT_DOUBLE_EQ(same.allowed_confined,
                   std::max(0.03, 2 * own.sigma_confined_sem_MPa / own.sigma_confined_MPa));
  EXPECT_TRUE(same.agrees);
  const std::string j = cal::fresh_seed_json(same).str();
  const std::string err = j.substr(j.find("\"relative_error\""));
  const std::string allowed = j.substr(j.find("\"allowed\""));
  EXPECT_EQ(cli::json_number(err, "sigma_confined"), 0) << j;
  EXPECT_DOUBLE_EQ(cli::json_number(allowed, "sigma_confined"), same.allowed_confined) << j;
  EXPECT_NE(cal::fresh_seed_text(same).find("sigma_confined"), std::string::npos);

  const double off = std::max(0.3, 20 * own.sigma_confined_sem_MPa / own.sigma_confined_MPa);
  t.sigma_confined_MPa = own.sigma_confined_MPa / (1 + off);
  const cal::FreshSeedCheck wrong = cal::fresh_seed_check(fit, kPoint, t, 2, 0);
  EXPECT_EQ(wrong.err_c, 0);
  EXPECT_EQ(wrong.err_f, 0);
  EXPECT_NEAR(wrong.err_confined, off, 1e-12);
  EXPECT_FALSE(wrong.agrees);
}

// The forward validation of a three-target fit runs the confined prism in every case, with the
// case's compression edit: the same run as the forward's own at that edit, its error against
// the target, and its summary; a two-target forward's rows have no confined run and its JSON no
// confined key.
TEST(ThreeTargetValidation, RunsAndJudgesTheConfinedPrismInEveryCase) {
  const cal::DemForward forward = cal::make_forward(three_target_config(kSmall, 1));
  const cal::Strengths truth = forward(kPoint, true, true);
  ASSERT_TRUE(truth.ok) << truth.message;
  cal::Targets t;
  t.sigma_c_MPa = truth.sigma_c_MPa, t.sigma_f_MPa = truth.sigma_f_MPa;
  t.sigma_confined_MPa = truth.sigma_confined_MPa * 1.1;
  cal::ValidationOptions o;
  o.dt_fractions = {0.7};
  const std::vector<cal::ValidationCase> cases = cal::validation_cases(o, forward, kPoint);
  ASSERT_EQ(cases.size(), 1u);
  const cal::ValidationReport r =
      cal::run_validation(forward, kPoint, t, cases, {}, cal::baseline_row(truth, t));
  ASSERT_EQ(r.rows.size(), 2u);
  const cal::ValidationRow& fit = r.rows[0];
  ASSERT_TRUE(fit.confined.has_value());
  EXPECT_EQ(fit.err_confined, truth.sigma_confined_MPa / *t.sigma_confined_MPa - 1);
  const cal::ValidationRow& row = r.rows[1];
  ASSERT_TRUE(row.ok);
  ASSERT_TRUE(row.confined.has_value());
  const cal::SceneRun k = forward.run_scene(cal::SceneKind::Confined, kPoint, cases[0].compression);
  EXPECT_EQ(row.confined->peak_stress_MPa, k.peak_stress_MPa);
  EXPECT_NE(k.peak_stress_MPa, truth.sigma_confined_MPa);  // the edit reached the prism
  EXPECT_DOUBLE_EQ(row.err_confined, k.peak_stress_MPa / *t.sigma_confined_MPa - 1);
  ASSERT_FALSE(r.groups.empty());
  EXPECT_DOUBLE_EQ(r.groups[0].mean_confined, fit.err_confined);  // the fit's own group
  const std::string j = cal::validation_json(r).str();
  EXPECT_NE(j.find("\"err_sigma_confined\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"mean_err_sigma_confined\""), std::string::npos) << j;
  EXPECT_NE(cal::validation_table(r, t).find("err_k %"), std::string::npos);

  cal::CalibrationConfig plain_config;
  plain_config.set = kSmall;
  const cal::DemForward plain = cal::make_forward(plain_config);
  cal::Targets t2 = t;
  t2.sigma_confined_MPa.reset();
  const cal::ValidationReport r2 = cal::run_validation(plain, kPoint, t2, cases);
  ASSERT_EQ(r2.rows.size(), 1u);
  EXPECT_FALSE(r2.rows[0].confined.has_value());
  EXPECT_EQ(r2.rows[0].compression.peak_stress_MPa, row.compression.peak_stress_MPa);
  EXPECT_EQ(cal::validation_json(r2).str().find("confined"), std::string::npos);
}

// `icedem validate` of a parameter file with a sigma_confined target: the target in the JSON,
// every row with the confined prism's error (0 for the fresh run of the point the targets came
// from, the lattice being deterministic), and the progress lines with its strength. The same
// target given by --sigma-confined to a file without it: the text table with its columns.
TEST(ThreeTargetValidation, TheCommandJudgesTheConfinedTarget) {
  namespace fs = std::filesystem;
  const fs::path dir = cli::temp_dir("test_three_targets_validate");
  const cal::Strengths truth =
      cal::make_forward(three_target_config(kSmall, 1))(kPoint, true, true);
  ASSERT_TRUE(truth.ok) << truth.message;
  std::ostringstream fitted, confined;
  fitted << std::setprecision(17)
         << "[targets]\ndataset = \"\"\nsigma_c_MPa = " << truth.sigma_c_MPa
         << "\nsigma_f_MPa = " << truth.sigma_f_MPa << "\n";
  confined << std::setprecision(17) << truth.sigma_confined_MPa;
  const std::string point = "[fitted]\nsigma_n_MPa = 0.5\nalpha = 0.7\nmu_b = 0.3\n";
  std::ofstream(dir / "three.toml")
      << fitted.str() << "sigma_confined_MPa = " << confined.str() << "\n"
      << point;
  std::ofstream(dir / "two.toml") << fitted.str() << point;
  std::string sets;
  for (const std::string& s : kSmall) sets += " --set " + s;
  const cli::Output o =
      cli::icedem("validate three.toml --dt-fractions 0.7 --json" + sets, dir, dir);
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_DOUBLE_EQ(cli::json_number(o.out, "sigma_confined_MPa", "targets"),
                   truth.sigma_confined_MPa);
  EXPECT_EQ(cli::json_number(o.out, "err_sigma_confined", "rows"), 0) << o.out;
  EXPECT_TRUE(std::isfinite(cli::json_number(o.out, "err_sigma_confined", "dt_fraction 0.7")))
      << o.out;
  EXPECT_NE(o.err.find("sigma_confined"), std::string::npos) << o.err;
  const cli::Output text = cli::icedem(
      "validate two.toml --sigma-confined " + confined.str() + " --dt-fractions 0.7 --quiet" + sets,
      dir, dir);
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("sigma_k"), std::string::npos) << text.out;
  const cli::Output plain =
      cli::icedem("validate two.toml --dt-fractions 0.7 --quiet" + sets, dir, dir);
  ASSERT_EQ(plain.code, 0) << plain.err;
  EXPECT_EQ(plain.out.find("sigma_k"), std::string::npos) << plain.out;
  fs::remove_all(dir);
}

}  // namespace
