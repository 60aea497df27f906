// The calibration's optimiser plumbing on an analytic stand-in for the DEM (no simulation):
// sigma_c = sigma_n (3.2 + 13 mu_b) g(alpha), sigma_f = 2 sigma_n h(alpha), shaped like the
// paper's Eqs. 13-14 and homogeneous of degree one in sigma_n as docs/model.md 9 says the DEM is.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <stdexcept>

#include "calibrate/problem/objective.h"
#include "calibrate/problem/parameters.h"
#include "calibrate/solvers/fit.h"
#include "calibrate/solvers/scaling_method.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/calibration_result.h"

namespace {

// What validate() says about x; empty when it accepts x.
template <class T>
std::string rejection(const T& x) {
  try {
    x.validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

using cal::Evaluation;
using cal::FitOptions;
using cal::FitResult;
using cal::Method;
using cal::Objective;
using cal::ParameterSpace;
using cal::ParamSpec;
using cal::parse_method;
using cal::Point;
using cal::Strengths;
using cal::Targets;

// The options these tests were written for: a budget of 60 points, tolerance 0.005 and a
// difference step of 0.03, tighter than a calibration's defaults.
FitOptions optim_options() {
  FitOptions o;
  o.max_evaluations = 60;
  o.rel_tolerance = 0.005;
  o.fd_step = 0.03;
  return o;
}

double g(double alpha) {
  return 0.6 + 0.4 * alpha / (0.5 + alpha);
}
double h(double alpha) {
  return 0.8 + 0.2 * std::exp(-alpha);
}

// The known optimum: the paper's alpha = 1, sigma_n^b = 0.74 MPa and mu_b = 0.1.
constexpr double kSigmaN = 0.74, kMuB = 0.1, kAlpha = 1.0;

Strengths analytic(const Point& p) {
  Strengths s;
  s.ok = true;
  s.sigma_c_MPa = p.sigma_n_MPa * (3.2 + 13 * p.mu_b) * g(p.alpha());
  s.sigma_f_MPa = 2.0 * p.sigma_n_MPa * h(p.alpha());
  return s;
}

// A staircase of tiny steps, like bond breaks: every strength is quantised to 0.2 % of its
// value at the optimum, flat between jumps, so a tiny difference step sees no slope. The
// optimum stays reachable (the rounding error is at most 0.1 %, the tolerance 0.5 %).
Strengths jumpy(const Point& p) {
  const Strengths at_optimum = analytic({kSigmaN, kAlpha * kSigmaN, kMuB});
  Strengths s = analytic(p);
  const double qc = 0.002 * at_optimum.sigma_c_MPa, qf = 0.002 * at_optimum.sigma_f_MPa;
  s.sigma_c_MPa = qc * std::round(s.sigma_c_MPa / qc);
  s.sigma_f_MPa = qf * std::round(s.sigma_f_MPa / qf);
  return s;
}

Targets truth_targets() {
  const Strengths s = analytic({kSigmaN, kAlpha * kSigmaN, kMuB});
  Targets t;
  t.sigma_c_MPa = s.sigma_c_MPa;
  t.sigma_f_MPa = s.sigma_f_MPa;
  return t;
}

// sigma_n (log scale) and mu_b free, alpha fixed at 1 as the paper does; the start is far off.
ParameterSpace two_free() {
  return ParameterSpace({{cal::Param::SigmaN, 0.1, 2.0, 0.3, true, false, 0},
                         {cal::Param::Alpha, 0, 0, 0, false, true, kAlpha},
                         {cal::Param::MuB, 0.0, 0.3, 0.25, false, false, 0}});
}

// A Forward that records every point it is asked for, and checks the bounds.
struct Recorder {
  std::function<Strengths(const Point&)> model = analytic;
  std::atomic<int> calls{0};
  std::atomic<int> outside{0};
  cal::Forward forward() {
    return [this](const Point& p, bool, bool) {
      ++calls;
      if (p.sigma_n_MPa < 0.1 || p.sigma_n_MPa > 2.0 || p.mu_b < 0 || p.mu_b > 0.3) ++outside;
      return model(p);
    };
  }
};

void expect_optimum(const FitResult& r, double tol_sigma_n = 0.01, double tol_mu_b = 0.01) {
  EXPECT_TRUE(r.converged) << to_string(r.method) << ": " << r.stop_reason;
  EXPECT_NEAR(r.parameters.at("sigma_n_MPa"), kSigmaN, tol_sigma_n) << to_string(r.method);
  EXPECT_NEAR(r.parameters.at("mu_b"), kMuB, tol_mu_b) << to_string(r.method);
  EXPECT_NEAR(r.parameters.at("alpha"), kAlpha, 1e-12) << to_string(r.method);
  for (double x : r.residuals) EXPECT_LT(std::abs(x), 0.005) << to_string(r.method);
}

TEST(ParameterSpace, MapsUnitBoxBothWays) {
  const ParameterSpace s = two_free();
  ASSERT_TRUE(rejection(s).empty());
  ASSERT_EQ(s.dim(), 2);
  EXPECT_EQ(s.free_names(), (std::vector<std::string>{"sigma_n_MPa", "mu_b"}));
  // Log map: u = 0.5 is the geometric mean of the bounds.
  EXPECT_NEAR(s.to_physical(0, 0.5), std::sqrt(0.1 * 2.0), 1e-12);
  EXPECT_NEAR(s.to_physical(1, 0.5), 0.15, 1e-12);
  EXPECT_NEAR(s.to_unit(0, s.to_physical(0, 0.3)), 0.3, 1e-12);
  // Out-of-box coordinates are clamped: no point outside the bounds ever reaches the model.
  EXPECT_DOUBLE_EQ(s.to_physical(0, 1.7), 2.0);
  const Point p = s.resolve({0.5, 0.0});
  EXPECT_NEAR(p.sigma_s_MPa, p.sigma_n_MPa * kAlpha, 1e-12);
  EXPECT_EQ(p.mu_b, 0.0);
  EXPECT_NEAR(s.dphysical_du(0, 0.5), p.sigma_n_MPa * std::log(20.0), 1e-12);
  // Names not listed take Table 1: alpha = 0.5, mu_b = 0.
  const Point q =
      ParameterSpace({{cal::Param::SigmaN, 0.1, 2.0, 0.74, false, false, 0}}).resolve({0.0});
  EXPECT_NEAR(q.sigma_s_MPa, 0.05, 1e-12);
  EXPECT_EQ(q.mu_b, 0.0);
}

TEST(ParameterSpace, RejectsBadSpecs) {
  std::string e;
  // A parameter is named only where it is read: an unknown name has no Param.
  EXPECT_FALSE(cal::parse_param("sigma_x").has_value());
  for (const cal::Param q :
       {cal::Param::SigmaN, cal::Param::SigmaS, cal::Param::Alpha, cal::Param::MuB})
    EXPECT_EQ(cal::parse_param(cal::to_string(q)), q);
  EXPECT_FALSE(
      (e = rejection(ParameterSpace({{cal::Param::MuB, 0.3, 0.1, 0.2, false, false, 0}}))).empty());
  EXPECT_FALSE(
      (e = rejection(ParameterSpace({{cal::Param::MuB, 0.0, 0.3, 0.5, false, false, 0}}))).empty());
  EXPECT_NE(e.find("initial"), std::string::npos) << e;
  EXPECT_FALSE(
      (e = rejection(ParameterSpace({{cal::Param::MuB, 0.0, 0.3, 0.1, true, false, 0}}))).empty());
  EXPECT_NE(e.find("log"), std::string::npos) << e;
  EXPECT_FALSE((e = rejection(ParameterSpace({{cal::Param::SigmaS, 0.1, 1, 0.5, false, false, 0},
                                              {cal::Param::Alpha, 0.2, 2, 1, false, false, 0}})))
                   .empty());
  EXPECT_NE(e.find("both"), std::string::npos) << e;
  EXPECT_FALSE((e = rejection(ParameterSpace({{cal::Param::MuB, 0, 0.3, 0.1, false, false, 0},
                                              {cal::Param::MuB, 0, 0.3, 0.1, false, false, 0}})))
                   .empty());
  EXPECT_FALSE(
      (e = rejection(ParameterSpace({{cal::Param::Alpha, 0, 0, 0, false, true, -1}}))).empty());
}

TEST(FitOptions, ValidateRejectsBadOptions) {
  std::string e;
  EXPECT_TRUE((e = rejection(FitOptions{})).empty()) << e;
  auto bad = [&](auto change) {
    FitOptions o = optim_options();
    change(o);
    return !(e = rejection(o)).empty();
  };
  // The scaling method is run_calibration's, not fit()'s
  EXPECT_TRUE(bad([](FitOptions& o) { o.method = Method::Scaling; }));
  EXPECT_NE(e.find("method = 'scaling' is unknown"), std::string::npos) << e;
  EXPECT_TRUE(bad([](FitOptions& o) { o.max_evaluations = 0; }));
  EXPECT_TRUE(bad([](FitOptions& o) { o.rel_tolerance = 0; }));
  EXPECT_TRUE(bad([](FitOptions& o) { o.fd_step = 0; }));
  EXPECT_TRUE(bad([](FitOptions& o) { o.fd_step = 0.7; }));
  EXPECT_TRUE(bad([](FitOptions& o) { o.threads = 0; }));
  EXPECT_TRUE(bad([](FitOptions& o) { o.scatter = -1; }));
  EXPECT_TRUE(bad([](FitOptions& o) { o.global_share = 0; }));
  // fit() refuses them before any run.
  Recorder rec;
  Objective obj(rec.forward(), two_free(), truth_targets());
  FitOptions o = optim_options();
  o.fd_step = -1;
  EXPECT_THROW(cal::fit(obj, o), std::invalid_argument);
  EXPECT_EQ(rec.calls, 0);
}

TEST(Targets, WeightedRelativeResiduals) {
  Targets t;
  t.sigma_c_MPa = 2.0;
  t.ratio = 2.0;
  t.w_ratio = 0.5;
  ASSERT_TRUE(rejection(t).empty());
  EXPECT_TRUE(t.need_c() && t.need_f());  // the ratio needs both tests
  const auto r = cal::residuals(t, Strengths{true, "", 3.0, 1.0});
  ASSERT_EQ(r.size(), 2u);
  EXPECT_DOUBLE_EQ(r[0], 0.5);
  EXPECT_DOUBLE_EQ(r[1], 0.25);
  EXPECT_FALSE(rejection(Targets{}).empty());
}

TEST(Objective, CachesAndCountsHits) {
  Recorder rec;
  std::vector<Evaluation> journal;
  Objective obj(rec.forward(), two_free(), truth_targets(),
                [&](const Evaluation& e) { journal.push_back(e); });
  const Evaluation a = obj.evaluate({0.3, 0.4});
  const Evaluation b = obj.evaluate({0.3, 0.4});
  EXPECT_EQ(rec.calls, 1);
  EXPECT_EQ(obj.runs(), 1);
  EXPECT_EQ(obj.hits(), 1);
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(journal.size(), 1u);  // a hit is not journalled again
  // A batch with duplicates, run on 4 threads: each distinct point runs once.
  const std::vector<std::vector<double>> batch = {{0.1, 0.1}, {0.2, 0.2}, {0.1, 0.1},
                                                  {0.3, 0.4}, {0.2, 0.2}, {0.9, 0.9}};
  const auto out = obj.evaluate_batch(batch, 4);
  EXPECT_EQ(rec.calls, 4);
  EXPECT_EQ(obj.runs(), 4);
  EXPECT_EQ(obj.hits(), 4);  // one before, two duplicates and {0.3, 0.4} again
  EXPECT_EQ(out[0].point, out[2].point);
  EXPECT_EQ(journal.size(), 4u);
  EXPECT_EQ(obj.history().size(), 4u);
}

// Every method finds the known optimum from a far start, and never leaves the bounds.
class EveryMethod : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryMethod, FindsKnownOptimumWithinBounds) {
  Recorder rec;
  Objective obj(rec.forward(), two_free(), truth_targets());
  FitOptions o = optim_options();  // a budget of 60 runs (global methods: 36 search + 24 polish)
  o.method = *parse_method(GetParam());
  const FitResult r = cal::fit(obj, o);
  expect_optimum(r);
  EXPECT_EQ(rec.outside, 0);
  EXPECT_LE(r.history.size(), static_cast<size_t>(o.max_evaluations + 4));
  EXPECT_EQ(r.evaluations, rec.calls);
  std::printf("[ counts   ] %-10s forward runs %3d (sensitivity included), hits %3d: %s\n",
              GetParam().c_str(), r.evaluations, r.cache_hits, r.stop_reason.c_str());
}

INSTANTIATE_TEST_SUITE_P(Calibrate, EveryMethod, ::testing::ValuesIn(cal::fit_methods()),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

TEST(Sensitivity, JacobianAndUncertaintyAtTheOptimum) {
  Recorder rec;
  Objective obj(rec.forward(), two_free(), truth_targets());
  const FitResult r = cal::fit(obj, optim_options());
  ASSERT_TRUE(r.converged) << r.stop_reason;
  ASSERT_EQ(r.jacobian.rows(), 2);
  ASSERT_EQ(r.jacobian.cols(), 2);
  // d r_f / d sigma_n = 1 / sigma_n (sigma_f is proportional to it), and r_f ignores mu_b.
  EXPECT_NEAR(r.jacobian_physical(1, 0), 1.0 / r.parameters.at("sigma_n_MPa"), 0.02);
  EXPECT_NEAR(r.jacobian_physical(1, 1), 0.0, 1e-9);
  // d r_c / d mu_b = 13 / (3.2 + 13 mu_b).
  EXPECT_NEAR(r.jacobian_physical(0, 1), 13 / (3.2 + 13 * r.parameters.at("mu_b")), 0.05);
  EXPECT_TRUE(std::isfinite(r.condition_number));
  EXPECT_GT(r.condition_number, 1.0);
  ASSERT_EQ(r.parameter_sigma.size(), 2u);
  // 10 % scatter in sigma_f alone puts 10 % on sigma_n.
  EXPECT_NEAR(r.parameter_sigma[0], 0.1 * kSigmaN, 0.01);
  EXPECT_GT(r.parameter_sigma[1], 0.0);
  EXPECT_TRUE(std::isfinite(r.parameter_sigma[1]));
}

// The difference step must straddle the staircase: at Ceres' default scale (1e-6) every
// difference is zero or a spike; at 3 % of the box the trend shows through.
TEST(Jumpy, DifferenceStepMustStraddleTheJumps) {
  Recorder rec;
  rec.model = jumpy;
  Objective wide(rec.forward(), two_free(), truth_targets());
  FitOptions o = optim_options();
  o.method = Method::CeresLm;
  o.max_evaluations = 100;
  const FitResult good = cal::fit(wide, o);
  expect_optimum(good, 0.02, 0.02);

  Objective narrow(rec.forward(), two_free(), truth_targets());
  o.fd_step = 1e-6;
  const FitResult bad = cal::fit(narrow, o);
  EXPECT_FALSE(bad.converged) << bad.stop_reason;
  std::printf("[ jumpy    ] fd_step 0.03: %d runs, %s | fd_step 1e-6: %d runs, %s\n",
              good.evaluations, good.stop_reason.c_str(), bad.evaluations, bad.stop_reason.c_str());

  // The derivative-free methods and the surrogate cope with the staircase as it is.
  for (const std::string method : {"bobyqa", "cobyla", "ceres-surrogate"}) {
    Objective dfo(rec.forward(), two_free(), truth_targets());
    FitOptions b = optim_options();
    b.method = *parse_method(method);
    expect_optimum(cal::fit(dfo, b), 0.02, 0.02);
  }
}

// A forward that diverges on part of the domain: rejected points, never a NaN, and the fit
// still converges. The failing corner holds the start, so failures are certain.
Strengths fails_in_corner(const Point& p) {
  if (p.sigma_n_MPa < 0.4 && p.mu_b > 0.15) return Strengths{false, "diverged at step 123"};
  return analytic(p);
}

TEST(FailedRuns, AreRejectedAndTheFitStillConverges) {
  for (const std::string method : {"bobyqa", "cobyla", "sbplx", "neldermead", "direct-l"}) {
    Recorder rec;
    rec.model = fails_in_corner;
    Objective obj(rec.forward(), two_free(), truth_targets());
    FitOptions o = optim_options();
    o.method = *parse_method(method);
    const FitResult r = cal::fit(obj, o);
    expect_optimum(r);
    EXPECT_GT(r.failures, 0) << method;
    for (const Evaluation& e : r.history) {
      if (e.ok)
        EXPECT_TRUE(std::isfinite(e.cost));
      else
        EXPECT_TRUE(e.residuals.empty());
    }
  }
  // Ceres: start outside the failing set (a failed first point ends an LM solve), which lies
  // in the way: a stripe of sigma_n^b across the box and a band of low mu_b.
  Recorder rec;
  rec.model = [](const Point& p) {
    if (p.mu_b < 0.05 || (p.sigma_n_MPa > 0.45 && p.sigma_n_MPa < 0.5))
      return Strengths{false, "diverged"};
    return analytic(p);
  };
  ParameterSpace s({{cal::Param::SigmaN, 0.1, 2.0, 0.3, true, false, 0},
                    {cal::Param::Alpha, 0, 0, 0, false, true, kAlpha},
                    {cal::Param::MuB, 0.0, 0.3, 0.29, false, false, 0}});
  for (const std::string method : {"ceres-lm", "ceres-surrogate"}) {
    Objective obj(rec.forward(), s, truth_targets());
    FitOptions o = optim_options();
    o.method = *parse_method(method);
    const FitResult r = cal::fit(obj, o);
    expect_optimum(r);
    EXPECT_GT(r.failures, 0) << method;
    std::printf("[ failures ] %s: %d of %d runs failed, %s\n", method.c_str(), r.failures,
                r.evaluations, r.stop_reason.c_str());
  }
}

TEST(FailedRuns, EveryPointFailingStopsCleanly) {
  for (const std::string method : {"bobyqa", "cobyla", "direct-l", "ceres-lm", "ceres-surrogate"}) {
    Recorder rec;
    rec.model = [](const Point&) { return Strengths{false, "diverged"}; };
    Objective obj(rec.forward(), two_free(), truth_targets());
    FitOptions o = optim_options();
    o.method = *parse_method(method);
    const FitResult r = cal::fit(obj, o);
    EXPECT_FALSE(r.converged);
    EXPECT_LE(r.evaluations, 5) << method << ": " << r.stop_reason;
    EXPECT_EQ(r.failures, r.evaluations);
    EXPECT_TRUE(r.parameters.empty());
  }
}

// Resume: a second calibration seeded with the first one's journal replays the same
// trajectory from the cache and runs nothing; half a journal saves half the runs.
TEST(Resume, PreloadedJournalIsReused) {
  for (const std::string method : {"bobyqa", "cobyla", "ceres-lm", "ceres-surrogate", "crs2"}) {
    FitOptions o = optim_options();
    o.method = *parse_method(method);
    o.max_evaluations = 200;
    std::vector<Evaluation> journal;
    Recorder first;
    Objective a(first.forward(), two_free(), truth_targets(),
                [&](const Evaluation& e) { journal.push_back(e); });
    const FitResult ra = cal::fit(a, o);
    ASSERT_TRUE(ra.converged) << method;
    ASSERT_EQ(journal.size(), static_cast<size_t>(ra.evaluations));

    Recorder second;
    Objective b(second.forward(), two_free(), truth_targets());
    b.preload(journal);
    const FitResult rb = cal::fit(b, o);
    EXPECT_EQ(rb.evaluations, 0) << method;
    EXPECT_EQ(second.calls, 0) << method;
    EXPECT_EQ(rb.parameters, ra.parameters) << method;
    EXPECT_EQ(rb.history.size(), ra.history.size()) << method;

    // An interruption half way: the resumed fit runs only the missing half.
    const std::vector<Evaluation> half(journal.begin(), journal.begin() + journal.size() / 2);
    Recorder third;
    Objective c(third.forward(), two_free(), truth_targets());
    c.preload(half);
    const FitResult rc = cal::fit(c, o);
    EXPECT_EQ(rc.evaluations, ra.evaluations - static_cast<int>(half.size())) << method;
    EXPECT_EQ(rc.parameters, ra.parameters) << method;
  }
}

TEST(Identifiability, ThreeUnknownsTwoTargetsIsRefusedBeforeAnyRun) {
  const ParameterSpace three({{cal::Param::SigmaN, 0.1, 2.0, 0.5, true, false, 0},
                              {cal::Param::Alpha, 0.2, 2.0, 1.0, true, false, 0},
                              {cal::Param::MuB, 0.0, 0.3, 0.1, false, false, 0}});
  ASSERT_TRUE(rejection(three).empty());
  EXPECT_FALSE(cal::identifiable(three, truth_targets()));
  const std::string report = cal::identifiability_report(three, truth_targets());
  EXPECT_NE(report.find("NOT IDENTIFIABLE"), std::string::npos) << report;
  EXPECT_NE(report.find("alpha"), std::string::npos) << report;

  Recorder rec;
  Objective obj(rec.forward(), three, truth_targets());
  const FitResult r = cal::fit(obj, optim_options());
  EXPECT_FALSE(r.identifiable);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(rec.calls, 0);
  EXPECT_EQ(r.evaluations, 0);

  // Allowed anyway, the sensitivity shows the rank deficiency: 2 x 3 Jacobian.
  FitOptions o = optim_options();
  o.allow_underdetermined = true;
  o.method = Method::CeresLm;
  const FitResult u = cal::fit(obj, o);
  EXPECT_TRUE(u.converged) << u.stop_reason;
  EXPECT_TRUE(std::isinf(u.condition_number));
  for (double s : u.parameter_sigma) EXPECT_TRUE(std::isinf(s));

  // The ratio alone cannot fix sigma_n (docs/model.md 9); two strengths and alpha = 1 can.
  Targets ratio_only;
  ratio_only.ratio = 2.0;
  EXPECT_FALSE(cal::identifiable(
      ParameterSpace({{cal::Param::SigmaN, 0.1, 2.0, 0.5, true, false, 0}}), ratio_only));
  EXPECT_TRUE(cal::identifiable(ParameterSpace({{cal::Param::MuB, 0.0, 0.3, 0.1, false, false, 0}}),
                                ratio_only));
  EXPECT_TRUE(cal::identifiable(two_free(), truth_targets()));
}

// The analytic ratio is at least 3.2 g(1) / (2 h(1)) (mu_b = 0): a target below it cannot be
// met, and the fit ends unconverged at the nearest point, the bound mu_b = 0.
TEST(Unreachable, RatioBelowTheModelsMinimum) {
  const double min_ratio = 3.2 * g(1.0) / (2.0 * h(1.0));
  Targets t;
  t.ratio = 0.8 * min_ratio;
  const ParameterSpace s({{cal::Param::SigmaN, 0, 0, 0, false, true, 0.74},
                          {cal::Param::Alpha, 0, 0, 0, false, true, 1.0},
                          {cal::Param::MuB, 0.0, 0.3, 0.2, false, false, 0}});
  for (const std::string method :
       {"bobyqa", "cobyla", "neldermead", "direct-l", "ceres-lm", "ceres-surrogate"}) {
    Recorder rec;
    Objective obj(rec.forward(), s, t);
    FitOptions o = optim_options();
    o.method = *parse_method(method);
    const FitResult r = cal::fit(obj, o);
    EXPECT_FALSE(r.converged) << method;
    EXPECT_NEAR(r.parameters.at("mu_b"), 0.0, 1e-3) << method << ": " << r.stop_reason;
    EXPECT_NEAR(r.residuals.at(0), 0.25, 1e-3) << method;
    EXPECT_LE(r.history.size(), static_cast<size_t>(o.max_evaluations + 2)) << method;
    std::printf("[ no reach ] %-10s forward runs %3d: %s\n", method.c_str(), r.evaluations,
                r.stop_reason.c_str());
  }
}

TEST(Budget, StopsAtMaxEvaluations) {
  for (const std::string method : {"bobyqa", "direct-l", "ceres-lm", "ceres-surrogate"}) {
    Recorder rec;
    Objective obj(rec.forward(), two_free(), truth_targets());
    FitOptions o = optim_options();
    o.method = *parse_method(method);
    o.max_evaluations = 7;
    o.sensitivity = false;
    const FitResult r = cal::fit(obj, o);
    EXPECT_FALSE(r.converged) << method;
    EXPECT_LE(r.evaluations, 7) << method;
    EXPECT_NE(r.stop_reason.find("max_evaluations"), std::string::npos) << r.stop_reason;
    EXPECT_EQ(r.stop, cal::FitStop::MaxEvaluations) << method << ": " << r.stop_reason;
  }
}

// The batch evaluator runs the stencils side by side; the answer does not depend on it.
TEST(Threads, SameAnswerForAnyWorkerCount) {
  FitResult r[2];
  for (int i = 0; i < 2; ++i) {
    Recorder rec;
    Objective obj(rec.forward(), two_free(), truth_targets());
    FitOptions o = optim_options();
    o.method = Method::CeresLm;
    o.threads = i == 0 ? 1 : 4;
    r[i] = cal::fit(obj, o);
  }
  EXPECT_EQ(r[0].parameters, r[1].parameters);
  EXPECT_EQ(r[0].evaluations, r[1].evaluations);
}

// The scaling method on a stand-in with a cascade step, as a perfect lattice can have near a
// target (docs/calibration.md section 2): sigma_f = 2.5 sigma_n, sigma_c = sigma_n
// (5 + 5 mu_b) times `jump` above a step at mu_b = 0.082 + 0.03 (sigma_n - 1) (the step moves
// with sigma_n, as the real one does), linear across a ramp of width `ramp` (0: a true step).
struct StepModel {
  double jump = 1.09, ramp = 0.0;
  Strengths operator()(const Point& p) const {
    const double mu_step = 0.082 + 0.03 * (p.sigma_n_MPa - 1.0);
    double factor = 1.0;
    if (ramp <= 0)
      factor = p.mu_b > mu_step ? jump : 1.0;
    else
      factor = 1.0 + (jump - 1.0) * std::clamp((p.mu_b - mu_step) / ramp, 0.0, 1.0);
    Strengths s;
    s.ok = true;
    s.sigma_c_MPa = p.sigma_n_MPa * (5.0 + 5.0 * p.mu_b) * factor;
    s.sigma_f_MPa = 2.5 * p.sigma_n_MPa;
    return s;
  }
};

// The space of the default constraint: sigma_n^b free (log), alpha = 1, mu_b in [0, 1].
ParameterSpace default_space() {
  return ParameterSpace({{cal::Param::SigmaN, 0.05, 5.0, 0.74, true, false, 0},
                         {cal::Param::Alpha, 0, 0, 0, false, true, 1.0},
                         {cal::Param::MuB, 0.0, 1.0, 0.0, false, false, 0}});
}

Targets ratio_targets(double ratio) {
  Targets t;
  t.sigma_f_MPa = 2.5;
  t.sigma_c_MPa = ratio * 2.5;
  return t;
}

// The ratio at the step is 2.164 below and 2.359 above (sigma_n = 1); a target of 2.26 lies in
// the jump, 4 % from either side: no sigma_n^b splits that into two errors below 1 %. The
// iteration must see the collapsed bracket and say so, well before the budget is spent.
TEST(ScalingStep, ACollapsedBracketAcrossTheTargetIsReportedNotCrossedForever) {
  int calls = 0;
  const StepModel model;
  Objective obj(
      [&](const Point& p, bool, bool) {
        ++calls;
        return model(p);
      },
      default_space(), ratio_targets(2.26));
  cal::ScalingOptions o;
  o.max_evaluations = 30;
  const cal::ScalingResult r = cal::scaling_solve(obj, o);
  EXPECT_FALSE(r.converged);
  EXPECT_FALSE(r.reachable);
  EXPECT_EQ(r.stop_reason, cal::Verdict::Discontinuous) << r.reason;
  EXPECT_LT(r.runs, 20) << "the budget was spent crossing the step";
  ASSERT_TRUE(r.step.has_value());
  EXPECT_EQ(r.step->parameter, cal::Param::MuB);
  EXPECT_EQ(r.step->quantity, cal::ShapeQuantity::Ratio);
  EXPECT_NEAR(r.step->target, 2.26, 1e-12);
  EXPECT_LT(r.step->below_value, 2.26);
  EXPECT_GT(r.step->above_value, 2.26);
  EXPECT_LT(std::abs(r.step->above_t - r.step->below_t), o.bracket_min_width);
  // The step really lies there (its position at the bracket ends' sigma_n).
  const double at = 0.082 + 0.03 * (0.5 * (r.step->below_sigma_n + r.step->above_sigma_n) - 1.0);
  EXPECT_NEAR(0.5 * (r.step->below_t + r.step->above_t), at, 0.002);
  EXPECT_NE(r.reason.find("not reached"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("jumps across its target"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("alpha = 1"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("nearest point found"), std::string::npos) << r.reason;
  // The nearest point is the best one visited, not a fit.
  ASSERT_TRUE(r.best.has_value());
  EXPECT_FALSE(cal::within_tolerance(r.best->residuals, o.rel_tolerance));
  EXPECT_EQ(calls, r.runs);
  std::printf("[ step     ] %d forward points: %s\n", r.runs, r.reason.c_str());
}

// The same step with the target just above it (2.34: the upper side starts at +0.8 %, within
// the 2 % that sigma_n^b can split into two errors below 1 %): the Bohai mean's situation, so
// the step must not be reported. (On this stand-in the iteration then stalls at 1.9 % - it
// proposes the same point twice - instead of converging; a known limit of the iteration at a
// step, left open: see docs/calibration.md section 2.)
TEST(ScalingStep, AStepWhoseUpperSideIsWithinReachIsNotReported) {
  const StepModel model;
  Objective obj([&](const Point& p, bool, bool) { return model(p); }, default_space(),
                ratio_targets(2.34));
  cal::ScalingOptions o;
  o.max_evaluations = 30;
  const cal::ScalingResult r = cal::scaling_solve(obj, o);
  EXPECT_NE(r.stop_reason, cal::Verdict::Discontinuous) << r.reason;
  EXPECT_FALSE(r.step.has_value());
  EXPECT_TRUE(r.reachable);
  std::printf("[ step     ] within reach: %s after %d points (%s)\n",
              cal::to_string(r.stop_reason).c_str(), r.runs, r.reason.c_str());
}

// A steep but continuous ramp (9 % over mu_b 0.004, four times the collapse width) holds a
// root: the iteration must find it, not call it a step.
TEST(ScalingStep, ASteepRampIsNotAStep) {
  StepModel model;
  model.ramp = 0.004;
  Objective obj([&](const Point& p, bool, bool) { return model(p); }, default_space(),
                ratio_targets(2.26));
  cal::ScalingOptions o;
  o.max_evaluations = 30;
  const cal::ScalingResult r = cal::scaling_solve(obj, o);
  EXPECT_TRUE(r.converged) << cal::to_string(r.stop_reason) << ": " << r.reason;
  EXPECT_NE(r.stop_reason, cal::Verdict::Discontinuous);
}

// The verdict of a fit says which errors it covers: the targets', not the implied ratio's, and
// for an ensemble whether it needed the noise allowance.
TEST(Verdict, ConvergedReasonNamesTheTargetsAndTheImpliedRatio) {
  Strengths s;
  s.ok = true;
  s.sigma_c_MPa = 2.56 * 1.0091;
  s.sigma_f_MPa = 1.08 * (1 - 0.0099);
  Targets two;
  two.sigma_c_MPa = 2.56;
  two.sigma_f_MPa = 1.08;
  const std::string r = cal::converged_reason(two, s, 0.01);
  EXPECT_NE(r.find("sigma_c and sigma_f are within 1 % of their targets (+0.91 %, -0.99 %)"),
            std::string::npos)
      << r;
  EXPECT_NE(r.find("the ratio sigma_c / sigma_f they imply (2.37) is +1.92 % off, not a target"),
            std::string::npos)
      << r;
  EXPECT_EQ(r.find("every relative error"), std::string::npos) << r;
  // A ratio target is covered and named; no "implied" sentence then.
  Targets three = two;
  three.ratio = 2.56 / 1.08;
  const std::string r3 = cal::converged_reason(three, s, 0.01);
  EXPECT_NE(r3.find("sigma_c, sigma_f and the ratio sigma_c / sigma_f are within 1 %"),
            std::string::npos)
      << r3;
  EXPECT_EQ(r3.find("imply"), std::string::npos) << r3;
  Targets one;
  one.sigma_f_MPa = 1.08;
  EXPECT_NE(
      cal::converged_reason(one, s, 0.01).find("sigma_f is within 1 % of its target (-0.99 %)"),
      std::string::npos);
  // An ensemble point reached within its noise says so, with each target's 2 sem.
  Strengths e;
  e.ok = true;
  e.sigma_c_MPa = 3.0 * 1.0216;
  e.sigma_f_MPa = 1.3 * (1 - 0.0313);
  e.sigma_c_sem_MPa = 0.0164 * 3.0;  // 2 sem = 3.28 % of the target
  e.sigma_f_sem_MPa = 0.0237 * 1.3;  // 4.74 %
  Targets bohai;
  bohai.sigma_c_MPa = 3.0;
  bohai.sigma_f_MPa = 1.3;
  const std::string re = cal::converged_reason(bohai, e, 0.01);
  EXPECT_NE(re.find("sigma_c and sigma_f are within max(1 %, 2 sem) of their targets (+2.16 %, "
                    "-3.13 %; 2 sem 3.28 %, 4.74 %)"),
            std::string::npos)
      << re;
  // Within the tolerance itself, the noise is not mentioned.
  e.sigma_c_MPa = 3.0 * 1.005;
  e.sigma_f_MPa = 1.3 * 0.995;
  EXPECT_NE(cal::converged_reason(bohai, e, 0.01)
                .find("within 1 % of their targets (+0.50 %, "
                      "-0.50 %)"),
            std::string::npos)
      << cal::converged_reason(bohai, e, 0.01);
}

// The whole calibration as a library call (cal::calibrate on a stand-in forward, no CLI): the
// outcome, and the result document, HDF5 record and report built from it carry its values.
TEST(CalibrationResult, LibraryCallReturnsTheOutcomeAndItsDocuments) {
  cal::CalibrationConfig c;
  const Targets t = truth_targets();
  c.sigma_c_MPa = *t.sigma_c_MPa;
  c.sigma_f_MPa = *t.sigma_f_MPa;
  c.mu_b.upper = 0.3;
  Recorder rec;
  const cal::CalibrationResult r = cal::calibrate(c, rec.forward(), nullptr);
  const cal::CalibrationOutcome& o = r.outcome;
  ASSERT_TRUE(o.feasible) << cal::to_string(o.status) << ": " << o.reason;
  EXPECT_EQ(o.status, cal::Verdict::Converged);
  EXPECT_NEAR(o.fit.point.sigma_n_MPa, kSigmaN, 0.01 * kSigmaN);
  EXPECT_NEAR(o.fit.point.mu_b, kMuB, 0.01);
  EXPECT_EQ(o.fit.point.alpha(), 1.0);
  EXPECT_EQ(o.evaluations, rec.calls.load() - o.sensitivity_evaluations);
  // sigma_n^b and mu_b free, alpha fixed: the sigma_n^b column is the scaling law's, and only
  // mu_b is differenced (2 points, not 4).
  EXPECT_EQ(o.fit.stencil, cal::SensitivityStencil::ScalingLaw);
  EXPECT_EQ(o.sensitivity_evaluations, 2);
  EXPECT_TRUE(o.run_overrides.empty());  // a stand-in has no run files

  const std::string j = cal::result_json(r).str();
  auto has = [&](const std::string& entry) {
    EXPECT_NE(j.find(entry), std::string::npos) << entry << " missing in " << j;
  };
  using io::Json;
  has("{\"feasible\": true, \"status\": \"converged\", \"reason\": \"" + o.reason + "\"");
  has("\"targets\": {\"sigma_c_MPa\": " + Json::number(*t.sigma_c_MPa) +
      ", \"sigma_f_MPa\": " + Json::number(*t.sigma_f_MPa) + "}");
  has("\"constraint\": {\"fix\": \"alpha\", \"value\": 1}");
  has("\"method\": \"scaling\", \"start\": \"paper+scaling\"");
  has("\"parameters\": {\"sigma_n_MPa\": " + Json::number(o.fit.point.sigma_n_MPa) +
      ", \"sigma_s_MPa\": " + Json::number(o.fit.point.sigma_s_MPa) +
      ", \"alpha\": 1, \"mu_b\": " + Json::number(o.fit.point.mu_b) + "}");
  has("\"achieved\": {\"sigma_c_MPa\": " + Json::number(o.fit.strengths.sigma_c_MPa) +
      ", \"sigma_f_MPa\": " + Json::number(o.fit.strengths.sigma_f_MPa));
  has("\"relative_error\": {\"sigma_c\": " + Json::number(o.fit.residuals.at(0)));
  has("\"evaluations\": " + std::to_string(o.evaluations) + ", ");
  has("\"sensitivity\": {\"free\": [\"sigma_n_MPa\", \"mu_b\"]");
  has("\"uncertainty\": {\"scatter\": 0.1, \"parameter_sigma\": {\"sigma_n_MPa\": " +
      Json::number(o.fit.parameter_sigma.at(0)));
  has("\"sensitivity_stencil\": \"scaling_law\"");
  has("\"run_overrides\": []");
  EXPECT_EQ(j.find("\"nearest_reachable\""), std::string::npos);
  EXPECT_EQ(j.find("\"validation\""), std::string::npos);
  EXPECT_EQ(j.find("\"out\""), std::string::npos);  // no journal

  const cal::ResultRecord record = cal::result_record(r);
  EXPECT_EQ(record.texts.at("result_json"), j);
  EXPECT_EQ(record.attributes.at("status"), "converged");
  EXPECT_EQ(
      record.arrays.at("point").values,
      (std::vector<double>{o.fit.point.sigma_n_MPa, o.fit.point.sigma_s_MPa, o.fit.point.mu_b}));
  EXPECT_EQ(record.arrays.at("jacobian_unit").dims, (std::vector<unsigned long long>{2, 2}));
  EXPECT_NE(record.texts.at("result_toml").find("[fitted]"), std::string::npos);

  const std::string report = cal::result_report(r);
  EXPECT_EQ(report.rfind("calibration of (sigma_c ", 0), 0u) << report;
  EXPECT_NE(report.find("  feasible         yes, status converged\n  reason           " + o.reason +
                        "\n"),
            std::string::npos)
      << report;
  EXPECT_NE(report.find("  alpha            1 (fixed)"), std::string::npos) << report;
  EXPECT_NE(report.find("  stencil          scaling_law\n"), std::string::npos) << report;
}

}  // namespace
