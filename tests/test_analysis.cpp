// Sweep analysis: the fit routines on synthetic data with known coefficients, the paper's
// relations recovered from a synthetic grid that obeys them exactly, the strength-ratio
// summaries, the scaling-law check, failed runs, and the table round trip.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "study/analysis.h"
#include "study/sweep.h"
#include "study/sweep_runner.h"

namespace fs = std::filesystem;

namespace {

const std::vector<double> kStrengths = {0.1, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0};  // MPa
const std::vector<double> kMu = {0.0, 0.1, 0.2, 0.3};

// A grid that obeys the paper exactly: homogeneous of degree one in the strengths
// (docs/model.md 9), Eq. 13 on the diagonal for sigma_c and Eq. 14 for sigma_f; off the diagonal
// some smooth function of alpha.
std::vector<study::SweepRow> paper_grid() {
  std::vector<study::SweepRow> rows;
  std::int64_t point = 0;
  for (double mu : kMu)
    for (double sn : kStrengths)
      for (double ss : kStrengths) {
        const double alpha = ss / sn;
        const double c = (13.27 * mu + 3.19) * sn * std::pow(alpha, 0.3);
        const double f = 2.03 * sn * std::pow(alpha, 0.1);
        rows.push_back({point, "compression", sn, ss, mu, c, "ok", ""});
        rows.push_back({point, "bending", sn, ss, mu, f, "ok", ""});
        ++point;
      }
  return rows;
}

}  // namespace

TEST(Fit, LineRecoversKnownCoefficients) {
  const std::vector<double> x = {0, 0.1, 0.2, 0.3};
  std::vector<double> y;
  for (double v : x) y.push_back(6.59 * v + 1.57);
  const study::LinearFit f = study::fit_line(x, y);
  EXPECT_NEAR(f.slope, 6.59, 1e-12);
  EXPECT_NEAR(f.intercept, 1.57, 1e-12);
  EXPECT_NEAR(f.r2, 1.0, 1e-12);
  EXPECT_EQ(f.n, 4u);
}

TEST(Fit, LineOnNoisyDataMatchesTheNormalEquations) {
  // y = 2 x + 1 plus residuals +-0.1 that sum to zero and are orthogonal to x: the least
  // squares line is exactly y = 2 x + 1, and r2 = 1 - SS_res / SS_tot is known in closed form.
  const std::vector<double> x = {0, 1, 2, 3};
  const std::vector<double> e = {0.1, -0.1, -0.1, 0.1};
  std::vector<double> y;
  for (std::size_t i = 0; i < x.size(); ++i) y.push_back(2 * x[i] + 1 + e[i]);
  const study::LinearFit f = study::fit_line(x, y);
  EXPECT_NEAR(f.slope, 2.0, 1e-12);
  EXPECT_NEAR(f.intercept, 1.0, 1e-12);
  // SS_res = 0.04; SS_tot = sum (y - 4)^2 = 2.9^2 + 1.1^2 + 0.9^2 + 3.1^2 = 20.04.
  EXPECT_NEAR(f.r2, 1.0 - 0.04 / 20.04, 1e-12);
}

TEST(Fit, LineRecoversSlopeUnderRandomNoise) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<double> x, y;
  for (int i = 0; i < 400; ++i) {
    x.push_back(0.3 * i / 399.0);
    y.push_back(13.27 * x.back() + 3.19 + noise(rng));
  }
  const study::LinearFit f = study::fit_line(x, y);
  EXPECT_NEAR(f.slope, 13.27, 0.05);
  EXPECT_NEAR(f.intercept, 3.19, 0.01);
  EXPECT_GT(f.r2, 0.99);
}

TEST(Fit, ProportionalThroughTheOrigin) {
  const std::vector<double> x = {0.1, 0.5, 1.0, 2.0};
  std::vector<double> y;
  for (double v : x) y.push_back(2.03 * v);
  const study::LinearFit f = study::fit_proportional(x, y);
  EXPECT_NEAR(f.slope, 2.03, 1e-12);
  EXPECT_EQ(f.intercept, 0.0);
  EXPECT_NEAR(f.r2, 1.0, 1e-12);
  // y = 2 x + 1 through the origin: slope sum(x y) / sum(x^2), worse r2.
  std::vector<double> z;
  for (double v : x) z.push_back(2 * v + 1);
  const study::LinearFit g = study::fit_proportional(x, z);
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < x.size(); ++i) sxy += x[i] * z[i], sxx += x[i] * x[i];
  EXPECT_NEAR(g.slope, sxy / sxx, 1e-12);
  EXPECT_LT(g.r2, 0.9);
}

TEST(Fit, TooFewPointsGiveNoFit) {
  EXPECT_TRUE(std::isnan(study::fit_line({1.0}, {2.0}).slope));
  EXPECT_TRUE(std::isnan(study::fit_line({1.0, 1.0}, {2.0, 3.0}).slope));  // no spread in x
  EXPECT_TRUE(std::isnan(study::fit_proportional({}, {}).slope));
  EXPECT_TRUE(std::isnan(study::fit_proportional({0.0}, {1.0}).slope));
}

TEST(Analysis, RecoversThePaperRelationsFromAnExactGrid) {
  const study::Analysis a = study::analyze(paper_grid());
  EXPECT_EQ(a.runs, 392u);
  EXPECT_EQ(a.failed, 0u);
  EXPECT_EQ(a.pairs, 196u);
  // Eq. 13 and Eq. 14 exactly; Eq. 12 is their quotient on the diagonal, linear in mu_b.
  EXPECT_NEAR(a.eq13.slope, 13.27, 1e-9);
  EXPECT_NEAR(a.eq13.intercept, 3.19, 1e-9);
  EXPECT_NEAR(a.eq13.r2, 1.0, 1e-12);
  EXPECT_EQ(a.eq13.n, 4u);
  EXPECT_NEAR(a.eq14.slope, 2.03, 1e-12);
  EXPECT_NEAR(a.eq14.r2, 1.0, 1e-12);
  EXPECT_EQ(a.eq14.n, 28u);
  EXPECT_NEAR(a.eq12.slope, 13.27 / 2.03, 1e-9);
  EXPECT_NEAR(a.eq12.intercept, 3.19 / 2.03, 1e-9);
  EXPECT_NEAR(a.eq12.r2, 1.0, 1e-12);
  EXPECT_EQ(a.eq12.n, 28u);
  ASSERT_EQ(a.eq14_per_mu.size(), 4u);
  for (const study::MuFit& m : a.eq14_per_mu) EXPECT_NEAR(m.fit.slope, 2.03, 1e-12);

  // Ratio summaries: per mu_b over the grid and on the diagonal.
  ASSERT_EQ(a.ratio_grid.size(), 4u);
  const study::RatioStats* g0 = study::at_mu(a.ratio_grid, 0.0);
  ASSERT_NE(g0, nullptr);
  EXPECT_EQ(g0->n, 49u);
  const double r0 = 3.19 / 2.03;
  EXPECT_NEAR(g0->min, r0 * std::pow(0.05, 0.2), 1e-9);  // alpha = 0.1 / 2.0
  EXPECT_NEAR(g0->max, r0 * std::pow(20.0, 0.2), 1e-9);
  const study::RatioStats* d3 = study::at_mu(a.ratio_diagonal, 0.3);
  ASSERT_NE(d3, nullptr);
  EXPECT_EQ(d3->n, 7u);
  EXPECT_NEAR(d3->mean, (13.27 * 0.3 + 3.19) / 2.03, 1e-9);
  EXPECT_EQ(study::at_mu(a.ratio_grid, 0.5), nullptr);

  // The scaling law holds exactly: every group of equal alpha and mu_b has zero spread.
  ASSERT_EQ(a.scaling.size(), 2u);
  for (const study::ScalingCheck& c : a.scaling) {
    EXPECT_GT(c.groups, 0u);
    EXPECT_LT(c.max_spread, 1e-12) << c.scene;
  }
}

TEST(Analysis, ScalingCheckFindsAViolation) {
  std::vector<study::SweepRow> rows = paper_grid();
  // sigma_c of one run 10 % high: the group (alpha = 2, mu_b = 0.1) holding it spreads.
  for (study::SweepRow& r : rows)
    if (r.scene == "compression" && r.sigma_n == 0.5 && r.sigma_s == 1.0 && r.mu_b == 0.1)
      r.sigma *= 1.1;
  const study::Analysis a = study::analyze(rows);
  const study::ScalingCheck& c = a.scaling.front();
  ASSERT_EQ(c.scene, "compression");
  EXPECT_NEAR(c.worst.alpha, 2.0, 1e-12);
  EXPECT_NEAR(c.worst.mu_b, 0.1, 1e-12);
  EXPECT_EQ(c.worst.sigma_n, (std::vector<double>{0.25, 0.5, 0.75, 1.0}));
  // Normalised values 1, 1.1, 1, 1 (times a constant): spread 0.1 / 1.025.
  EXPECT_NEAR(c.max_spread, 0.1 / 1.025, 1e-9);
  EXPECT_LT(a.scaling.back().max_spread, 1e-12);  // bending untouched
}

TEST(Analysis, FailedRunsAreCountedAndLeftOut) {
  std::vector<study::SweepRow> rows = paper_grid();
  rows[0].status = "diverged";  // compression at point 0 (mu_b 0, 0.1 / 0.1: on the diagonal)
  rows[3].status = "no_peak";   // bending at point 1
  const study::Analysis a = study::analyze(rows);
  EXPECT_EQ(a.runs, 392u);
  EXPECT_EQ(a.failed, 2u);
  EXPECT_EQ(a.ok, 390u);
  EXPECT_EQ(a.pairs, 194u);
  EXPECT_EQ(a.eq12.n, 27u);
  EXPECT_NEAR(a.eq13.slope, 13.27, 1e-9);  // the relations still hold on the rest
}

TEST(Analysis, RunsThatLostToolContactAreCountedAndLeftOut) {
  std::vector<study::SweepRow> rows = paper_grid();
  // A bending run far off the relations (a re-contact "peak"), flagged as the kernel flags it.
  rows[1].sigma *= 3;  // bending at point 0 (diagonal, mu_b 0)
  rows[1].contact_lost = true;
  const study::Analysis a = study::analyze(rows);
  EXPECT_EQ(a.failed, 0u);
  EXPECT_EQ(a.contact_lost, 1u);
  EXPECT_EQ(a.ok, 392u);
  EXPECT_EQ(a.pairs, 195u);
  EXPECT_EQ(a.eq12.n, 27u);
  EXPECT_NEAR(a.eq14.slope, 2.03, 1e-9);  // unpolluted by the flagged run
}

TEST(Analysis, ReadsASweepTable) {
  // A sweep's table filled with made-up results: the rows come back as written.
  const std::string text = R"(
[sweep]
scenes = ["compression", "bending"]
[axes]
"material.mu_b" = [0.0, 0.2]
"material.sigma_n_MPa" = [0.5, 1.0]
"material.sigma_s_MPa" = [0.5, 1.0]
"imperfections.seed" = [1, 2]
)";
  const study::Sweep s =
      study::parse_sweep(toml::parse(text, std::string_view("t.toml")), "t.toml", text);
  const fs::path p =
      fs::temp_directory_path() / ("icedem_analysis_" + std::to_string(::getpid()) + ".h5");
  io::TableFile t = io::TableFile::create(p.string(), study::sweep_table_spec(s));
  std::vector<io::Row> table_rows;
  for (const study::RunPoint& r : s.runs) {
    dem::Result x;
    x.status = dem::Status::Ok;
    const dem::Material& m = r.config.material;
    const double sb = m.sigma_n / 1e6;
    x.peak_stress =
        (r.scene == 0 ? (13.27 * m.mu_b + 3.19) : 2.03) * sb * 1e6 * (m.sigma_s / m.sigma_n);
    table_rows.push_back(study::sweep_row(s, r, x));
  }
  t.append_many(table_rows);
  const std::vector<study::SweepRow> rows = study::sweep_rows(io::TableFile::open(p.string()));
  fs::remove(p);
  ASSERT_EQ(rows.size(), s.runs.size());
  EXPECT_EQ(rows[3].scene, "bending");
  EXPECT_EQ(rows[3].point, 1);
  EXPECT_EQ(rows[3].others, "imperfections.seed = 2");
  const study::Analysis a = study::analyze(rows);
  EXPECT_NEAR(a.eq13.slope, 13.27, 1e-9);
  EXPECT_NEAR(a.eq14.slope, 2.03, 1e-9);
  // Groups differ by seed: two seeds x (alpha 0.5, 1, 2) x two mu_b... only alpha = 1 has two
  // strengths, so 2 mu_b x 2 seeds groups per scene.
  ASSERT_EQ(a.scaling.size(), 2u);
  EXPECT_EQ(a.scaling[0].groups, 4u);
}

TEST(Analysis, RejectsOtherTables) {
  const fs::path p =
      fs::temp_directory_path() / ("icedem_analysis_j_" + std::to_string(::getpid()) + ".h5");
  io::TableSpec spec;
  spec.kind = "calibration journal";
  spec.fingerprint = "x";
  spec.columns = {{"a", io::Column::Type::Float64, ""}};
  io::TableFile::create(p.string(), spec);
  EXPECT_THROW(study::sweep_rows(io::TableFile::open(p.string())), std::runtime_error);
  fs::remove(p);
}
