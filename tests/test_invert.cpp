// Batch inversion (calibrate/workflow/invert.h): the pairs file reader, a round trip on an analytic
// stand-in (pairs made from known parameters come back), an infeasible pair, and a round trip
// on the real DEM with a small fast scene.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/invert.h"
#include "tests/analytic_strengths.h"

namespace {

namespace fs = std::filesystem;

using testing_forward::analytic;

fs::path temp_dir() {
  const fs::path d =
      fs::temp_directory_path() / ("icedem_test_invert_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

TEST(PairsCsv, ReadsAndRejectsWithFileColumnAndLine) {
  const fs::path dir = temp_dir();
  const fs::path p = dir / "pairs.csv";
  std::ofstream(p)
      << "# comment\nid,sigma_c_MPa,sigma_f_MPa,note\na,2.56,1.08,\"x, y\"\nb,5.98,2.42,\n";
  const auto pairs = cal::read_pairs_csv(p.string());
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0].id, "a");
  EXPECT_DOUBLE_EQ(pairs[1].sigma_f_MPa, 2.42);
  std::ofstream(p) << "id,sigma_c_MPa\na,2.5\n";
  try {
    cal::read_pairs_csv(p.string());
    FAIL() << "no error";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(e.key, "sigma_f_MPa");
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
  }
  std::ofstream(p) << "id,sigma_c_MPa,sigma_f_MPa\na,2.5,1.0\nb,two,1.0\n";
  try {
    cal::read_pairs_csv(p.string());
    FAIL() << "no error";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(e.key, "sigma_c_MPa");
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
  // The shipped examples read.
  EXPECT_GE(cal::read_pairs_csv(std::string(ICEDEM_SOURCE_DIR) + "/examples/pairs.csv").size(), 4u);
  EXPECT_EQ(
      cal::read_pairs_csv(std::string(ICEDEM_SOURCE_DIR) + "/datasets/examples/pairs_synthetic.csv")
          .size(),
      12u);
  fs::remove_all(dir);
}

TEST(Invert, AnalyticRoundTripSharesTheTableAndFlagsTheInfeasible) {
  // Pairs from known parameters (alpha = 1), plus one with a ratio below the model's minimum.
  const std::vector<cal::Point> truth = {
      {0.3, 0.3, 0.1}, {0.5, 0.5, 0.3}, {1.2, 1.2, 0.55}, {0.8, 0.8, 0.0}};
  std::vector<cal::MeasuredPair> pairs;
  for (size_t i = 0; i < truth.size(); ++i) {
    const cal::Strengths s = analytic(truth[i]);
    pairs.push_back({"t" + std::to_string(i), s.sigma_c_MPa, s.sigma_f_MPa, 0});
  }
  pairs.push_back({"low-ratio", 0.5, 1.0, 0});
  std::atomic<int> calls{0};
  const cal::Forward f = [&](const cal::Point& p, bool, bool) {
    ++calls;
    return analytic(p);
  };
  cal::InvertOptions o;
  o.table_points = 7;
  const cal::InvertReport r = cal::invert(f, pairs, o);
  ASSERT_EQ(r.rows.size(), pairs.size());
  EXPECT_EQ(r.evaluations, calls.load());
  // Shared runs: a probe and the table, then at most 1 + polish checks per pair.
  EXPECT_LE(r.evaluations, 1 + o.table_points + static_cast<int>(pairs.size()) * (1 + o.polish));
  for (size_t i = 0; i < truth.size(); ++i) {
    const cal::InvertRow& row = r.rows[i];
    EXPECT_TRUE(row.feasible) << row.pair.id << ": " << row.reason;
    EXPECT_TRUE(row.checked);
    EXPECT_TRUE(row.within_tolerance) << row.pair.id << " " << row.err_c << " " << row.err_f;
    EXPECT_NEAR(row.point.sigma_n_MPa, truth[i].sigma_n_MPa, 0.02 * truth[i].sigma_n_MPa)
        << row.pair.id;
    EXPECT_NEAR(row.point.mu_b, truth[i].mu_b, 0.02) << row.pair.id;
    EXPECT_DOUBLE_EQ(row.point.alpha(), 1.0);
  }
  const cal::InvertRow& bad = r.rows.back();
  EXPECT_FALSE(bad.feasible);
  EXPECT_NE(bad.reason.find("outside the reachable range"), std::string::npos) << bad.reason;
  EXPECT_EQ(bad.point.mu_b, 0.0);  // the nearest reachable point
  EXPECT_TRUE(bad.checked);
  // The CSV carries every row with its verdict.
  const std::string csv = cal::fitted_csv(r);
  EXPECT_NE(csv.find("id,sigma_c_MPa,sigma_f_MPa,ratio,feasible"), std::string::npos);
  EXPECT_NE(csv.find("low-ratio"), std::string::npos);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), static_cast<long>(pairs.size() + 1));

  // --check none: the table only; --check 2: two pairs.
  o.check = 0;
  calls = 0;
  const cal::InvertReport none = cal::invert(f, pairs, o);
  EXPECT_EQ(none.evaluations, 1 + o.table_points);
  for (const auto& row : none.rows) EXPECT_FALSE(row.checked);
  o.check = 2;
  const cal::InvertReport two = cal::invert(f, pairs, o);
  EXPECT_EQ(
      std::count_if(two.rows.begin(), two.rows.end(), [](const auto& x) { return x.checked; }), 2);
}

TEST(Invert, MuBFixedTabulatesAlpha) {
  const cal::Point truth{0.6, 0.9, 0.2};  // alpha 1.5
  const cal::Strengths s = analytic(truth);
  const cal::Forward f = [](const cal::Point& p, bool, bool) { return analytic(p); };
  cal::InvertOptions o;
  o.shape = cal::Param::Alpha;
  o.fixed_value = 0.2;
  o.lower = 0.2, o.upper = 5;
  o.table_points = 9;
  const cal::InvertReport r = cal::invert(f, {{"p", s.sigma_c_MPa, s.sigma_f_MPa, 0}}, o);
  ASSERT_TRUE(r.rows[0].feasible) << r.rows[0].reason;
  EXPECT_TRUE(r.rows[0].within_tolerance);
  EXPECT_NEAR(r.rows[0].point.alpha(), 1.5, 0.1);
  EXPECT_EQ(r.rows[0].point.mu_b, 0.2);
}

// A pair beyond the table when the table's last run failed (at mu_b = 1 the real compression
// test has no peak): the reason names the range the table covers, [0, 0.8], and the failed
// point, not the requested [0, 1].
TEST(Invert, RangeMessageNamesTheRangeTheTableCovers) {
  const cal::Forward f = [](const cal::Point& p, bool, bool) {
    if (p.mu_b > 0.95) {
      cal::Strengths s;
      s.message = "no peak before the displacement limit";
      return s;
    }
    return analytic(p);
  };
  cal::InvertOptions o;  // mu_b in [0, 1], 6 points: 0, 0.2, ..., 1
  o.check = 0;
  const cal::InvertReport r =
      cal::invert(f, {{"too-high", 50.0, 1.0, 0}, {"too-low", 0.5, 1.0, 0}}, o);
  ASSERT_EQ(r.table.t.size(), 5u);
  EXPECT_DOUBLE_EQ(r.table.t.back(), 0.8);
  for (const cal::InvertRow& row : r.rows) {
    EXPECT_FALSE(row.feasible) << row.pair.id;
    EXPECT_NE(row.reason.find("for mu_b in [0, 0.8]"), std::string::npos) << row.reason;
    EXPECT_NE(row.reason.find("run at mu_b = 1 failed"), std::string::npos) << row.reason;
    EXPECT_EQ(row.reason.find("in [0, 1]"), std::string::npos) << row.reason;
  }
  EXPECT_EQ(r.rows[0].point.mu_b, 0.8);  // the nearest reachable point: the table's end
  EXPECT_EQ(r.rows[1].point.mu_b, 0.0);
}

TEST(Invert, RoundTripOnTheRealDem) {
  cal::CalibrationConfig c;
  c.set = {"compression.diameter_mm=40", "bending.diameter_mm=24", "bending.length_mm=300",
           "bending.span_mm=240", "bending.loading_speed_m_s=0.0125"};
  const cal::DemForward dem = cal::make_forward(c);
  // Friction values where the small lattice's ratio is steep (it is flat between 0.33 and 0.45).
  const std::vector<cal::Point> truth = {{0.4, 0.4, 0.15}, {0.5, 0.5, 0.25}};
  std::vector<cal::MeasuredPair> pairs;
  for (size_t i = 0; i < truth.size(); ++i) {
    const cal::Strengths s = dem(truth[i], true, true);
    ASSERT_TRUE(s.ok) << s.message;
    pairs.push_back({"dem" + std::to_string(i), s.sigma_c_MPa, s.sigma_f_MPa, 0});
  }
  cal::InvertOptions o;
  o.table_points = 5;
  o.upper = 0.6;
  o.polish = 3;
  o.rel_tolerance = 0.02;
  const cal::InvertReport r = cal::invert(dem.forward(), pairs, o);
  for (size_t i = 0; i < truth.size(); ++i) {
    const cal::InvertRow& row = r.rows[i];
    EXPECT_TRUE(row.feasible) << row.reason;
    EXPECT_TRUE(row.within_tolerance) << row.pair.id << ": err " << row.err_c << ", " << row.err_f;
    EXPECT_NEAR(row.point.sigma_n_MPa, truth[i].sigma_n_MPa, 0.08 * truth[i].sigma_n_MPa)
        << row.pair.id;
    EXPECT_NEAR(row.point.mu_b, truth[i].mu_b, 0.08) << row.pair.id;
  }
  std::printf("[ invert   ] 2 DEM pairs: %d forward pairs in all (%d for the shared table)\n",
              r.evaluations, o.table_points + 1);
}

}  // namespace
