// The posterior (calibrate/solvers/posterior.h) on a cheap stand-in forward with the structure of
// the DEM's strengths (both proportional to sigma_n^b, the ratio growing with mu_b and alpha): the
// quadratic surrogate, the weighted quantiles and draws, a twin experiment with known noise
// (the 95 % intervals must cover the truth in at least 90 % of 20 repeats), the ridge of three
// free parameters, and a resume after an interruption that replays the same posterior.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "calibrate/problem/objective.h"
#include "calibrate/solvers/posterior.h"

namespace {

// sigma_c = sigma_n (4 + 2 alpha) (1 + 2.8 mu_b), sigma_f = 2.8 sigma_n (0.6 + 0.4 alpha).
cal::Strengths stand_in(const cal::Point& p, bool, bool) {
  cal::Strengths s;
  s.ok = true;
  const double a = p.alpha();
  s.sigma_c_MPa = p.sigma_n_MPa * (4 + 2 * a) * (1 + 2.8 * p.mu_b);
  s.sigma_f_MPa = 2.8 * p.sigma_n_MPa * (0.6 + 0.4 * a);
  return s;
}

// sigma_n^b in [0.05, 5] MPa (log), mu_b in [0, 1]; alpha fixed at 1 unless free.
cal::ParameterSpace space(bool alpha_free) {
  cal::ParamSpec sn{cal::Param::SigmaN, 0.05, 5.0, 0.74, true};
  cal::ParamSpec alpha{cal::Param::Alpha, 0.25, 4.0, 1.0, true, !alpha_free, 1.0};
  cal::ParamSpec mu{cal::Param::MuB, 0.0, 1.0, 0.2};
  return cal::ParameterSpace({sn, alpha, mu});
}

cal::Targets targets_of(const cal::Strengths& s) {
  cal::Targets t;
  t.sigma_c_MPa = s.sigma_c_MPa;
  t.sigma_f_MPa = s.sigma_f_MPa;
  return t;
}

cal::PosteriorOptions options(double scatter) {
  cal::PosteriorOptions o;
  o.scatter = {scatter, scatter, scatter, "test"};
  o.samples = 4000;
  o.predictive = 6;
  return o;
}

TEST(Surrogate, ReproducesAQuadraticExactly) {
  std::vector<cal::Evaluation> data;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 3; ++j) {
      cal::Evaluation e;
      e.ok = true;
      e.unit = {0.25 * i, 0.5 * j};
      const double x = e.unit[0], y = e.unit[1];
      e.strengths.sigma_c_MPa = std::exp(1 + x - 2 * y + 0.5 * x * y + x * x);
      e.strengths.sigma_f_MPa = std::exp(-y * y);
      data.push_back(e);
    }
  const cal::Surrogate s(data, 2);
  const cal::Surrogate::Outputs y = s.predict({0.3, 0.7});
  EXPECT_NEAR(y(0), 1 + 0.3 - 1.4 + 0.5 * 0.21 + 0.09, 1e-10);
  EXPECT_NEAR(y(1), -0.49, 1e-10);
  EXPECT_LT(s.rms().maxCoeff(), 1e-10);
  EXPECT_THROW(cal::Surrogate(std::vector<cal::Evaluation>(data.begin(), data.begin() + 5), 2),
               std::runtime_error);
}

TEST(WeightedQuantile, FollowsTheWeights) {
  EXPECT_EQ(cal::weighted_quantile({3, 1, 2}, {1, 1, 1}, 0.5), 2);
  EXPECT_EQ(cal::weighted_quantile({3, 1, 2}, {0.1, 0.1, 0.8}, 0.5), 2);
  EXPECT_EQ(cal::weighted_quantile({3, 1, 2}, {0.7, 0.1, 0.2}, 0.5), 3);
}

TEST(Draw, SystematicResamplingGivesDistinctHeavyPoints) {
  cal::PosteriorSamples p;
  p.unit = {{0.1}, {0.2}, {0.3}, {0.4}};
  p.weights = {0.0, 0.5, 0.0, 0.5};
  std::mt19937_64 rng(3);
  const auto d = cal::draw(p, 4, rng);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0][0], 0.2);
  EXPECT_EQ(d[1][0], 0.4);
}

// Twin experiment: the targets are the truth's strengths times lognormal noise of the scatter
// the posterior is told; its 95 % intervals must contain the truth in at least 18 of 20 repeats.
TEST(Twin, CredibleIntervalsCoverTheTruthWithKnownNoise) {
  const cal::Point truth{0.4, 0.4, 0.2};
  const cal::Strengths exact = stand_in(truth, true, true);
  const double noise = 0.08;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01(0, 1);
  int covered_sn = 0, covered_mu = 0, covered_both = 0;
  for (int rep = 0; rep < 20; ++rep) {
    cal::Strengths noisy = exact;
    noisy.sigma_c_MPa *= std::exp(noise * n01(rng));
    noisy.sigma_f_MPa *= std::exp(noise * n01(rng));
    cal::Objective obj(stand_in, space(false), targets_of(noisy));
    cal::PosteriorOptions o = options(noise);
    o.seed = 100 + rep;
    const cal::PosteriorResult r = cal::sample_posterior(obj, o);
    const auto& s = r.samples;
    const bool sn = s.q025[0] <= truth.sigma_n_MPa && truth.sigma_n_MPa <= s.q975[0];
    const bool mu = s.q025[1] <= truth.mu_b && truth.mu_b <= s.q975[1];
    covered_sn += sn, covered_mu += mu, covered_both += sn && mu;
    EXPECT_GT(s.ess, 500) << "repeat " << rep;
  }
  EXPECT_GE(covered_sn, 18);
  EXPECT_GE(covered_mu, 18);
  // Independent intervals, not a joint region: both hold together less often.
  EXPECT_GE(covered_both, 16);
}

// With no noise the posterior narrows onto the truth as the scatter shrinks, and the
// predictive check's medians sit on the targets.
TEST(Twin, PosteriorNarrowsWithTheScatterAndPredictsTheTargets) {
  const cal::Point truth{0.4, 0.4, 0.2};
  double prev_sd = 1e9;
  for (double scatter : {0.2, 0.05, 0.01}) {
    cal::Objective obj(stand_in, space(false), targets_of(stand_in(truth, true, true)));
    const cal::PosteriorResult r = cal::sample_posterior(obj, options(scatter));
    EXPECT_LT(r.samples.sd[1], prev_sd);
    prev_sd = r.samples.sd[1];
    ASSERT_EQ(r.predictive.runs.size(), 6u);
    EXPECT_NEAR(r.predictive.sigma_c.q50 / stand_in(truth, true, true).sigma_c_MPa, 1.0,
                2 * scatter);
    EXPECT_NEAR(r.predictive.sigma_f.q50 / stand_in(truth, true, true).sigma_f_MPa, 1.0,
                2 * scatter);
    EXPECT_EQ(r.evaluations, r.runs);  // nothing was journalled before
  }
}

// The model's own scatter (what realizations measure, through the ModelScatterOf hook) adds to
// the targets' in quadrature: the likelihood's sd is sqrt(0.03^2 + 0.04^2) = 0.05 and the
// posterior widens accordingly.
TEST(ModelScatter, RealizationScatterAddsInQuadrature) {
  const cal::Targets t = targets_of(stand_in({0.4, 0.4, 0.2}, true, true));
  cal::Objective a(stand_in, space(false), t), b(stand_in, space(false), t);
  cal::PosteriorOptions o = options(0.03);
  const cal::PosteriorResult plain = cal::sample_posterior(a, o);
  o.model_scatter_of = [](const cal::Evaluation&) { return cal::ModelScatter{0.04, 0.04}; };
  const cal::PosteriorResult wide = cal::sample_posterior(b, o);
  EXPECT_NEAR(wide.model.sigma_c, 0.04, 1e-12);
  EXPECT_NEAR(wide.sd[0], 0.05, 0.002);  // the surrogate of a smooth law adds almost nothing
  EXPECT_GT(wide.samples.sd[0], 1.4 * plain.samples.sd[0]);
  EXPECT_GT(wide.samples.sd[1], 1.4 * plain.samples.sd[1]);
}

// Three free parameters and two targets: the posterior is the ridge of points that fit. Every
// draw of it reproduces the targets within the scatter, while alpha spreads over a wide range
// and the others trade against it: sigma_f per sigma_n^b grows with alpha (sigma_n^b falls),
// the ratio falls with alpha (mu_b rises).
TEST(Ridge, ThreeFreeParametersGiveTheFamilyThatFits) {
  const cal::Point truth{0.4, 0.4, 0.2};
  const cal::Targets t = targets_of(stand_in(truth, true, true));
  cal::Objective obj(stand_in, space(true), t);
  cal::PosteriorOptions o = options(0.03);
  o.iterations = 4;
  const cal::PosteriorResult r = cal::sample_posterior(obj, o);
  const auto& s = r.samples;
  ASSERT_EQ(s.mean.size(), 3u);  // sigma_n, alpha, mu_b
  EXPECT_GT(s.q975[1] / s.q025[1], 3.0);
  EXPECT_LT(s.correlation(0, 1), -0.5);
  EXPECT_GT(s.correlation(1, 2), 0.3);
  ASSERT_EQ(r.predictive.runs.size(), 6u);
  for (const cal::Evaluation& e : r.predictive.runs) {
    EXPECT_NEAR(std::log(e.strengths.sigma_c_MPa / *t.sigma_c_MPa), 0, 4 * 0.03 + 0.02);
    EXPECT_NEAR(std::log(e.strengths.sigma_f_MPa / *t.sigma_f_MPa), 0, 4 * 0.03 + 0.02);
  }
}

// Two measured pairs at once share their forward runs: one batch per phase, one surrogate. Each
// posterior contains its own truth and not the other's, and the two cost fewer forward runs
// than two separate posteriors.
TEST(Shared, PosteriorsPerPairShareTheForwardRuns) {
  const cal::Point a{0.4, 0.4, 0.2}, b{0.8, 0.8, 0.35};
  const cal::Targets ta = targets_of(stand_in(a, true, true)),
                     tb = targets_of(stand_in(b, true, true));
  cal::Objective obj(stand_in, space(false), ta);
  const cal::PosteriorOptions o = options(0.03);
  const auto both = cal::sample_posteriors(obj, {{ta, {}}, {tb, {}}}, o);
  ASSERT_EQ(both.size(), 2u);
  int separate = 0;
  for (const cal::Targets& t : {ta, tb}) {
    cal::Objective one(stand_in, space(false), t);
    separate += cal::sample_posterior(one, o).runs;
  }
  EXPECT_EQ(both[0].design_runs, 8);  // one hypercube over the box serves both
  EXPECT_LT(both[0].runs, separate);
  EXPECT_EQ(both[0].runs, both[1].runs);  // the counts are the shared ones
  auto inside = [](const cal::PosteriorSamples& s, const cal::Point& p) {
    return s.q025[0] <= p.sigma_n_MPa && p.sigma_n_MPa <= s.q975[0] && s.q025[1] <= p.mu_b &&
           p.mu_b <= s.q975[1];
  };
  EXPECT_TRUE(inside(both[0].samples, a));
  EXPECT_TRUE(inside(both[1].samples, b));
  EXPECT_FALSE(inside(both[0].samples, b));
  EXPECT_FALSE(inside(both[1].samples, a));
  EXPECT_NEAR(both[1].predictive.sigma_c.q50 / *tb.sigma_c_MPa, 1.0, 0.06);
}

// A posterior interrupted mid-way (here: a budget that runs out inside a batch) and resumed from
// its journal replays the same batches: the earlier runs are cache hits, only the rest run, and
// the result is the uninterrupted one bit for bit.
TEST(Resume, AnInterruptedPosteriorResumesFromItsJournal) {
  const cal::Targets t = targets_of(stand_in({0.4, 0.4, 0.2}, true, true));
  const cal::PosteriorOptions o = options(0.05);
  cal::Objective whole(stand_in, space(false), t);
  const cal::PosteriorResult full = cal::sample_posterior(whole, o);

  std::vector<cal::Evaluation> journal;
  cal::Objective first(stand_in, space(false), t,
                       [&](const cal::Evaluation& e) { journal.push_back(e); });
  first.set_budget(full.evaluations / 2);
  EXPECT_THROW(cal::sample_posterior(first, o), cal::BudgetExhausted);
  ASSERT_EQ(static_cast<int>(journal.size()), full.evaluations / 2);

  cal::Objective second(stand_in, space(false), t);
  second.preload(journal);
  const cal::PosteriorResult resumed = cal::sample_posterior(second, o);
  EXPECT_EQ(resumed.runs, full.evaluations - static_cast<int>(journal.size()));
  EXPECT_EQ(resumed.evaluations, full.evaluations);
  EXPECT_EQ(resumed.samples.mean, full.samples.mean);
  EXPECT_EQ(resumed.samples.q975, full.samples.q975);
}

TEST(Options, BadValuesAreRefusedWithTheirName) {
  cal::PosteriorOptions o;
  o.scatter.sigma_c = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = {};
  o.design_width = 1.5;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

}  // namespace
