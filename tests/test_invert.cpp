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

#include "calibrate/problem/executor.h"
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
  EXPECT_EQ(bad.checks, 1);  // not polished: its point is already the nearest reachable one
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

// A ratio curve that is not monotone (the random packings' below alpha of about 0.6): every root
// is listed, the answer is the first whose sigma_n^b lies inside its bounds, and a ratio reached
// only outside them is infeasible with sigma_n^b clamped.
TEST(TableAnswer, NonMonotoneRatioTakesTheFirstRootInsideTheSigmaNBounds) {
  cal::ResponseTable tab;
  tab.grid = {cal::Param::Alpha, 0.0, 0.1, 1.6, 4};
  tab.sigma_n_ref = 1;
  tab.t = tab.grid.values();  // 0.1, 0.252, 0.635, 1.6
  tab.c_over_sn = {0.1, 0.25, 0.62, 1.4};
  tab.f_over_sn = {0.072, 0.24, 0.5, 0.52};
  for (size_t i = 0; i < tab.t.size(); ++i)
    tab.ratio.push_back(tab.c_over_sn[i] / tab.f_over_sn[i]);
  tab.c_over_sn_sem = tab.f_over_sn_sem = std::vector<double>(4, NAN);
  // Ratio 1.2: 1.389 -> 1.042 on the first segment, 1.042 -> 1.24 on the second.
  const auto root = [&](size_t i) {
    const double lo = tab.ratio[i] - 1.2, hi = tab.ratio[i + 1] - 1.2;
    return tab.t[i] + (tab.t[i + 1] - tab.t[i]) * lo / (lo - hi);
  };
  const auto sigma_n_at = [&](size_t i, double t) {
    const double w = (t - tab.t[i]) / (tab.t[i + 1] - tab.t[i]);
    const double c = tab.c_over_sn[i] + w * (tab.c_over_sn[i + 1] - tab.c_over_sn[i]);
    const double f = tab.f_over_sn[i] + w * (tab.f_over_sn[i + 1] - tab.f_over_sn[i]);
    return std::sqrt(1.2 / c * 1.0 / f);
  };
  const double t0 = root(0), t1 = root(1);
  ASSERT_GT(sigma_n_at(0, t0), 5.0);  // the first root needs a strong bond
  ASSERT_LT(sigma_n_at(1, t1), 5.0);

  const cal::TableAnswer in = cal::table_answer(tab, 1.2, 1.0, 0.01, 5.0);
  EXPECT_TRUE(in.feasible);
  EXPECT_FALSE(in.sigma_n_out_of_bounds);
  ASSERT_EQ(in.roots.size(), 2u);
  EXPECT_DOUBLE_EQ(in.roots[0], t0);
  EXPECT_DOUBLE_EQ(in.t, t1);
  EXPECT_NEAR(in.sigma_n_MPa, sigma_n_at(1, t1), 1e-12);

  const cal::TableAnswer wide = cal::table_answer(tab, 1.2, 1.0, 0.01, 50.0);
  EXPECT_TRUE(wide.feasible);
  EXPECT_DOUBLE_EQ(wide.t, t0);

  const cal::TableAnswer out = cal::table_answer(tab, 1.2, 1.0, 0.01, 1.0);
  EXPECT_FALSE(out.feasible);
  EXPECT_TRUE(out.sigma_n_out_of_bounds);
  EXPECT_DOUBLE_EQ(out.t, t0);
  EXPECT_EQ(out.sigma_n_MPa, 1.0);

  // The inversion's rows say so.
  cal::InvertOptions o;
  o.shape = cal::Param::Alpha, o.fixed_value = 0, o.lower = 0.1, o.upper = 1.6, o.table_points = 4;
  o.check = 0, o.sigma_n_upper = 5.0;
  const cal::Forward none = [](const cal::Point&, bool, bool) -> cal::Strengths {
    ADD_FAILURE() << "no run expected";
    return {};
  };
  const cal::InvertReport r = cal::invert(none, {{"two-roots", 1.2, 1.0, 0}}, o, {}, {}, &tab);
  EXPECT_TRUE(r.rows[0].feasible);
  EXPECT_NE(r.rows[0].reason.find("also reached at alpha = "), std::string::npos)
      << r.rows[0].reason;
  o.sigma_n_upper = 1.0;
  const cal::InvertReport q = cal::invert(none, {{"too-strong", 1.2, 1.0, 0}}, o, {}, {}, &tab);
  EXPECT_FALSE(q.rows[0].feasible);
  EXPECT_NE(q.rows[0].reason.find("only with sigma_n^b outside [0.01, 1] MPa"), std::string::npos)
      << q.rows[0].reason;
}

// On ensembles a check allows twice the standard error of (check - target): the first check of a
// table answer with the table's noise and its own, a polished check its own alone; single runs
// the tolerance. The forward reads sigma_f 5 % high with 2 % standard errors.
TEST(Invert, EnsembleChecksAllowTwiceTheStandardErrorOfCheckMinusTarget) {
  const cal::Strengths truth = analytic({0.5, 0.5, 0.3});
  const std::vector<cal::MeasuredPair> pairs = {{"p", truth.sigma_c_MPa, truth.sigma_f_MPa, 0}};
  cal::InvertOptions o;
  o.check = 0;
  const cal::Forward exact = [](const cal::Point& p, bool, bool) { return analytic(p); };
  cal::ResponseTable tab = cal::invert(exact, pairs, o).table;
  o.check = -1;
  std::atomic<int> calls{0};
  const cal::Forward ensemble = [&](const cal::Point& p, bool, bool) {
    ++calls;
    cal::Strengths s = analytic(p);
    s.sigma_f_MPa *= 1.05;
    s.sigma_c_sem_MPa = 0.02 * s.sigma_c_MPa, s.sigma_f_sem_MPa = 0.02 * s.sigma_f_MPa;
    s.realizations = 6;
    return s;
  };
  // The table's 2 % beside the check's: 2 sqrt(0.021^2 + 0.02^2) = 5.8 % > 5 %: one check.
  tab.realizations = 6;
  for (size_t i = 0; i < tab.t.size(); ++i)
    tab.c_over_sn_sem.at(i) = 0.02 * tab.c_over_sn[i],
    tab.f_over_sn_sem.at(i) = 0.02 * tab.f_over_sn[i];
  const cal::InvertRow a = cal::invert(ensemble, pairs, o, {}, {}, &tab).rows[0];
  EXPECT_EQ(a.checks, 1);
  EXPECT_TRUE(a.within_tolerance) << a.err_c << " " << a.err_f;
  EXPECT_NEAR(a.err_f, 0.05, 0.002);
  EXPECT_NEAR(a.allowed_f, 2 * std::hypot(0.02 * (1 + a.err_f), 0.02), 1e-3);
  // A table without noise: 2 x 2.1 % < 5 %, so the answer is polished; the polished check's
  // allowance is its own noise.
  for (size_t i = 0; i < tab.t.size(); ++i) tab.c_over_sn_sem[i] = tab.f_over_sn_sem[i] = 0;
  const cal::InvertRow b = cal::invert(ensemble, pairs, o, {}, {}, &tab).rows[0];
  EXPECT_GE(b.checks, 2);
  EXPECT_TRUE(b.within_tolerance) << b.err_c << " " << b.err_f;
  EXPECT_LT(std::abs(b.err_f), 0.04);
  EXPECT_NEAR(b.allowed_f, 2 * 0.02 * (1 + b.err_f), 1e-9);
  // Single runs: the tolerance.
  const cal::Forward single = [](const cal::Point& p, bool, bool) {
    cal::Strengths s = analytic(p);
    s.sigma_f_MPa *= 1.05;
    return s;
  };
  const cal::InvertRow c = cal::invert(single, pairs, o, {}, {}, &tab).rows[0];
  EXPECT_EQ(c.allowed_c, o.rel_tolerance);
  EXPECT_EQ(c.allowed_f, o.rel_tolerance);
}

// A polished row's answer was placed by its checks' runs: validate_polished_rows runs it once more
// through the fresh executor and judges it by the fresh-seed rule (its last check as the fit); a
// row whose first check agreed is validated by that check and costs no run.
TEST(Invert, PolishedRowsAreValidatedAtSeedsTheirChecksDidNotUse) {
  const std::vector<cal::MeasuredPair> pairs = {
      {"polished", analytic({0.5, 0.5, 0.3}).sigma_c_MPa, analytic({0.5, 0.5, 0.3}).sigma_f_MPa, 0},
      {"first", analytic({0.8, 0.8, 0.1}).sigma_c_MPa, analytic({0.8, 0.8, 0.1}).sigma_f_MPa, 0}};
  cal::InvertOptions o;
  o.check = 0;
  const cal::Forward exact = [](const cal::Point& p, bool, bool) { return analytic(p); };
  cal::ResponseTable tab = cal::invert(exact, pairs, o).table;
  tab.realizations = 6;
  for (size_t i = 0; i < tab.t.size(); ++i) tab.c_over_sn_sem.at(i) = tab.f_over_sn_sem.at(i) = 0;
  o.check = -1;
  // sigma_f reads 5 % high for the first pair only (2 % sems): it is polished, the other is not.
  const auto ensemble = [&](double bias_first) {
    return [&, bias_first](const cal::Point& p, bool, bool) {
      cal::Strengths s = analytic(p);
      if (p.mu_b > 0.2) s.sigma_f_MPa *= bias_first;
      s.sigma_c_sem_MPa = 0.02 * s.sigma_c_MPa, s.sigma_f_sem_MPa = 0.02 * s.sigma_f_MPa;
      s.realizations = 6;
      return s;
    };
  };
  const cal::Forward checks = ensemble(1.05);
  cal::InvertReport r = cal::invert(checks, pairs, o, {}, {}, &tab);
  ASSERT_GE(r.rows[0].checks, 2);
  ASSERT_EQ(r.rows[1].checks, 1);
  ASSERT_TRUE(r.rows[1].within_tolerance);
  const int before = r.evaluations;
  // Fresh seeds that read as the checks did: the polished answer agrees.
  cal::InvertReport same = r;
  std::atomic<int> calls{0};
  const cal::Forward like_checks = [&](const cal::Point& p, bool c, bool f) {
    ++calls;
    return checks(p, c, f);
  };
  cal::validate_polished_rows(same, o, cal::thread_executor(like_checks));
  EXPECT_EQ(calls.load(), 1);  // the polished row alone
  EXPECT_EQ(same.evaluations, before + 1);
  EXPECT_TRUE(same.fresh_checks);
  ASSERT_TRUE(same.rows[0].validation.has_value());
  EXPECT_TRUE(same.rows[0].validated);
  EXPECT_NEAR(
      same.rows[0].validation->allowed_f,
      2 * std::hypot(0.02 * (1 + same.rows[0].validation->err_f), 0.02 * (1 + same.rows[0].err_f)),
      1e-9);
  EXPECT_FALSE(same.rows[1].validation.has_value());
  EXPECT_TRUE(same.rows[1].validated);
  EXPECT_EQ(same.counts().validated, 2);
  // Fresh seeds that read sigma_f 15 % higher than the checks: it does not agree.
  cal::InvertReport other = r;
  cal::validate_polished_rows(other, o, cal::thread_executor(ensemble(1.05 * 1.15)));
  ASSERT_TRUE(other.rows[0].validation.has_value());
  EXPECT_NEAR(other.rows[0].validation->err_f, 1.15 * (1 + r.rows[0].err_f) - 1, 1e-9);
  EXPECT_FALSE(other.rows[0].validated);
  EXPECT_TRUE(other.rows[1].validated);
  const std::string json = cal::invert_json(other, o, "").str();
  EXPECT_NE(json.find("\"validated\": 1"), std::string::npos) << json;
  EXPECT_NE(json.find("\"validation\": {"), std::string::npos) << json;
  // Without fresh checks the rows carry no verdict of their own.
  EXPECT_EQ(cal::invert_json(r, o, "").str().find("\"validated\""), std::string::npos);
}

}  // namespace
