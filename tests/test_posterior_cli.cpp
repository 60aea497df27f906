// `icedem calibrate --posterior` end to end on the real DEM, small fast scene (compression at
// D = 40 mm, a 300 mm beam at D = 24 mm): a twin experiment (targets forward-run at known
// parameters, the posterior must contain them and predict the targets), the result file's
// samples and weights, a repeat that resumes from the journal and runs nothing, constraint none
// answered by the ridge instead of a refusal, and invert --posterior (a posterior per pair).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/calibration_posterior.h"
#include "io/hdf5_file.h"
#include "tests/cli.h"

namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kSmall = {"compression.diameter_mm=40", "bending.diameter_mm=24",
                                         "bending.length_mm=300", "bending.span_mm=240",
                                         "bending.loading_speed_m_s=0.0125"};
const cal::Point kTruth{0.5, 0.5, 0.25};  // alpha = 1

fs::path dir() {
  return cli::temp_dir("test_posterior_cli");
}

// The truth's strengths on the small scene.
const cal::Strengths& truth() {
  static const cal::Strengths s = [] {
    cal::CalibrationConfig c;
    c.set = kSmall;
    return cal::make_forward(c)(kTruth, true, true);
  }();
  return s;
}

// A calibration file for targets (sigma_c, sigma_f), a small posterior, and extra lines.
fs::path problem(const std::string& name, double sc, double sf, const std::string& extra = "") {
  std::string set;
  for (const std::string& o : kSmall) set += (set.empty() ? "\"" : ", \"") + o + "\"";
  const fs::path f = dir() / name;
  std::ofstream(f) << "[targets]\nsigma_c_MPa = " << sc << "\nsigma_f_MPa = " << sf
                   << "\nscatter = 0.05\n[scenes]\nset = [" << set
                   << "]\n[method]\nsensitivity = false\n"
                   << "[posterior]\ndesign_points = 6\niterations = 1\nbatch = 4\n"
                   << "predictive = 4\nsamples = 4000\n"
                   << extra;
  return f;
}

// The two numbers of "key": [lo, hi] after the key `after`.
std::pair<double, double> json_pair(const std::string& j, const std::string& key,
                                    const std::string& after) {
  const size_t from = j.find("\"" + after + "\"");
  const size_t k = j.find("\"" + key + "\": [", from);
  if (from == std::string::npos || k == std::string::npos) return {NAN, NAN};
  char* end = nullptr;
  const double lo = std::strtod(j.c_str() + k + key.size() + 5, &end);
  return {lo, std::strtod(end + 1, nullptr)};
}

// The model's own scatter at a point is the ensemble's standard error over its mean; a single
// run has none.
TEST(PosteriorModelScatter, IsTheEnsemblesRelativeStandardError) {
  cal::Evaluation e;
  e.strengths.ok = true;
  e.strengths.sigma_c_MPa = 2.0;
  e.strengths.sigma_f_MPa = 1.0;
  EXPECT_EQ(cal::realization_scatter(e).sigma_c, 0.0);
  EXPECT_EQ(cal::realization_scatter(e).sigma_f, 0.0);
  e.strengths.realizations = 6;
  e.strengths.sigma_c_sem_MPa = 0.1;
  e.strengths.sigma_f_sem_MPa = 0.03;
  EXPECT_DOUBLE_EQ(cal::realization_scatter(e).sigma_c, 0.05);
  EXPECT_DOUBLE_EQ(cal::realization_scatter(e).sigma_f, 0.03);
}

TEST(PosteriorCli, TwinOnTheDemContainsTheTruthAndResumes) {
  ASSERT_TRUE(truth().ok) << truth().message;
  const fs::path f = problem("twin.toml", truth().sigma_c_MPa, truth().sigma_f_MPa);
  const std::string out = (dir() / "twin.h5").string();
  const cli::Output o =
      cli::icedem("calibrate " + f.string() + " --posterior --json --restart --out " + out, dir());
  ASSERT_EQ(o.code, 0) << o.err;
  const auto sn = json_pair(o.out, "sigma_n_MPa", "ci95");
  const auto mu = json_pair(o.out, "mu_b", "ci95");
  EXPECT_LE(sn.first, kTruth.sigma_n_MPa);
  EXPECT_GE(sn.second, kTruth.sigma_n_MPa);
  EXPECT_LE(mu.first, kTruth.mu_b);
  EXPECT_GE(mu.second, kTruth.mu_b);
  EXPECT_NE(o.out.find("\"inside_ci95\": true"), std::string::npos);
  EXPECT_LT(std::abs(cli::json_number(o.out, "sigma_c", "median_relative_error")), 0.05);
  EXPECT_LT(std::abs(cli::json_number(o.out, "sigma_f", "median_relative_error")), 0.05);
  EXPECT_GT(cli::json_number(o.out, "effective_sample_size"), 100);
  const double used = cli::json_number(o.out, "forward_evaluations", "posterior");
  EXPECT_GE(used, 6 + 1 + 4 + 4 - 2);  // design + centre + batch + predictive, a few may merge

  // Samples (N x 2) and weights (N, sum 1) in the result.
  std::vector<hsize_t> dims;
  const std::vector<double> x = io::read_doubles(out, "/result/posterior_samples", &dims);
  const std::vector<double> w = io::read_doubles(out, "/result/posterior_weights");
  ASSERT_EQ(dims.size(), 2u);
  EXPECT_EQ(dims[1], 2u);
  EXPECT_EQ(dims[0], w.size());
  double sum = 0;
  for (double v : w) sum += v;
  EXPECT_NEAR(sum, 1.0, 1e-9);
  EXPECT_TRUE(io::has_object(out, "/result/predictive_strengths"));

  // The same command again: every forward pair comes from the journal, the answer is the same.
  const cli::Output again =
      cli::icedem("calibrate " + f.string() + " --posterior --json --out " + out, dir());
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(cli::json_number(again.out, "forward_runs", "posterior"), 0);
  EXPECT_EQ(cli::json_number(again.out, "forward_evaluations", "posterior"), used);
  EXPECT_EQ(json_pair(again.out, "mu_b", "ci95"), mu);
}

// Constraint none: no point fit exists, and the posterior over (sigma_n^b, alpha, mu_b) is the
// answer (exit 0) instead of the refusal (exit 2) that the point fit gives.
TEST(PosteriorCli, ConstraintNoneGivesTheRidgeInsteadOfARefusal) {
  ASSERT_TRUE(truth().ok) << truth().message;
  const fs::path f = problem("ridge.toml", truth().sigma_c_MPa, truth().sigma_f_MPa,
                             "[constraint]\nfix = \"none\"\n");
  const cli::Output refused = cli::icedem("calibrate " + f.string() + " --json --out ''", dir());
  EXPECT_EQ(refused.code, 2);
  const cli::Output o =
      cli::icedem("calibrate " + f.string() + " --posterior --json --restart --out " +
                      (dir() / "ridge.h5").string(),
                  dir());
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("\"status\": \"not_identifiable\""), std::string::npos);
  const auto alpha = json_pair(o.out, "alpha", "ci95");
  EXPECT_LT(alpha.first, alpha.second);
  EXPECT_EQ(o.out.find("\"point_fit\""), std::string::npos);
  EXPECT_GT(cli::json_number(o.out, "effective_sample_size"), 10);
}

// invert --posterior: every pair gets its posterior (the pairs share one set of forward runs),
// and the truth's pair contains the truth.
TEST(PosteriorCli, InvertGivesAPosteriorPerPair) {
  ASSERT_TRUE(truth().ok) << truth().message;
  const fs::path f = problem("pairs.toml", 1, 1);  // targets unused: the pairs are
  const fs::path csv = dir() / "pairs.csv";
  std::ofstream(csv) << "id,sigma_c_MPa,sigma_f_MPa\ntruth," << truth().sigma_c_MPa << ","
                     << truth().sigma_f_MPa << "\nother,3.5,1.5\n";
  const cli::Output o = cli::icedem(
      "invert " + csv.string() + " --calibration " + f.string() + " --posterior --json", dir());
  ASSERT_EQ(o.code, 0) << o.err;
  const size_t first = o.out.find("\"id\": \"truth\""), second = o.out.find("\"id\": \"other\"");
  ASSERT_NE(first, std::string::npos);
  ASSERT_NE(second, std::string::npos);
  const std::string row = o.out.substr(first, second - first);
  const auto sn = json_pair(row, "sigma_n_MPa", "ci95");
  const auto mu = json_pair(row, "mu_b", "ci95");
  EXPECT_LE(sn.first, kTruth.sigma_n_MPa);
  EXPECT_GE(sn.second, kTruth.sigma_n_MPa);
  EXPECT_LE(mu.first, kTruth.mu_b);
  EXPECT_GE(mu.second, kTruth.mu_b);
  EXPECT_NE(o.out.find("\"posterior\"", second), std::string::npos);
  // The counts are the shared runs: the same in both rows.
  EXPECT_EQ(cli::json_number(row, "forward_runs"),
            cli::json_number(o.out.substr(second), "forward_runs"));
}

}  // namespace
