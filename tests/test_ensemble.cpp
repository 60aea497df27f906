// Realization ensembles (calibrate/dem/ensemble.h): the ensemble's mean and standard error are
// those of its seeds' single runs, fresh seeds are other samples than the fit's, the noise-aware
// stop rule (calibrate/problem/noise.cpp) on a stand-in objective whose noise is known, difference
// steps kept above the noise, random packings built once per seed (dem/packing_cache.h), and the
// default (scaling) method's evaluations to a reachable target on the tiny random ensemble.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/dem/ensemble.h"
#include "calibrate/problem/objective.h"
#include "calibrate/problem/report_text.h"
#include "calibrate/solvers/fit.h"
#include "calibrate/solvers/scaling_method.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/journal.h"
#include "dem/packing_cache.h"
#include "dem/simulate.h"
#include "tests/small_scenes.h"

namespace {

using cal::Point;
using cal::Strengths;

// A tiny random compression sample and the small lattice beam with a position jitter, so that
// both scenes draw their sample by seed.
const std::vector<std::string>& kTiny = small_scenes::kTinyRandom;

const Point kPoint{0.5, 0.5, 0.1};

cal::DemForward tiny_forward(int realizations) {
  return cal::DemForward({cal::default_compression_path(), kTiny},
                         {cal::default_bending_path(), kTiny}, {}, realizations);
}

TEST(EnsembleStats, MeanSampleSdStandardErrorAndCv) {
  const cal::EnsembleStats s = cal::ensemble_stats({1.0, 2.0, 3.0, 6.0});
  EXPECT_EQ(s.n, 4);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_DOUBLE_EQ(s.sd, std::sqrt(14.0 / 3));
  EXPECT_DOUBLE_EQ(s.sem, std::sqrt(14.0 / 3) / 2);
  EXPECT_DOUBLE_EQ(s.cv, std::sqrt(14.0 / 3) / 3);
  const cal::EnsembleStats one = cal::ensemble_stats({2.5});
  EXPECT_DOUBLE_EQ(one.mean, 2.5);
  EXPECT_TRUE(std::isnan(one.sem));
}

// N realizations: seeds seed, seed + 1, ... of each scene; the strengths are the mean of those
// single runs and the standard error is theirs, exactly.
TEST(Realizations, AreTheMeanAndStandardErrorOfTheSeedsSingleRuns) {
  const cal::DemForward ensemble = tiny_forward(3);
  const Strengths s = ensemble(kPoint, true, true);
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_EQ(s.realizations, 3);
  const cal::DemForward single = tiny_forward(1);
  for (const cal::SceneKind scene : cal::kSceneKinds) {
    std::vector<double> v;
    const std::uint64_t seed = single.base_seed(scene);
    for (std::uint64_t k = 0; k < 3; ++k) {
      cal::SceneEdit e;
      e.seed = seed + k;
      v.push_back(single.run_scene(scene, kPoint, e).peak_stress_MPa);
    }
    const cal::EnsembleStats st = cal::ensemble_stats(v);
    const bool c = scene == cal::SceneKind::Compression;
    EXPECT_EQ(c ? s.sigma_c_MPa : s.sigma_f_MPa, st.mean) << cal::scene_name(scene);
    EXPECT_EQ(c ? s.sigma_c_sem_MPa : s.sigma_f_sem_MPa, st.sem) << cal::scene_name(scene);
    EXPECT_EQ(c ? s.sigma_c_cv : s.sigma_f_cv, st.cv) << cal::scene_name(scene);
    EXPECT_GT(st.sd, 0) << cal::scene_name(scene);  // the seeds are different samples
  }
}

// Every run of an ensemble evaluation reports itself as it ends: one line a run, naming its
// scene, its seed and its strength, counting the runs done, the last one closing the evaluation;
// a copy of the forward (the calibration's cal::Forward) and a fresh-seed forward report too.
TEST(Realizations, EachRunReportsItselfAsItEnds) {
  cal::DemForward f = tiny_forward(2);
  std::vector<std::string> lines;  // the progress is called one line at a time
  f.set_run_progress([&](const std::string& line) { lines.push_back(line); });
  const Strengths s = f.forward()(kPoint, true, true);
  ASSERT_TRUE(s.ok) << s.message;
  ASSERT_EQ(lines.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k)
    EXPECT_NE(lines[k].find("run " + std::to_string(k + 1) + " of 4: "), std::string::npos)
        << lines[k];
  EXPECT_NE(lines.back().find("evaluation done"), std::string::npos) << lines.back();
  EXPECT_NE(lines.front().find("left in this evaluation"), std::string::npos) << lines.front();
  const cal::DemForward single = tiny_forward(1);
  for (const cal::SceneKind scene : cal::kSceneKinds)
    for (std::uint64_t k = 0; k < 2; ++k) {
      cal::SceneEdit e;
      e.seed = single.base_seed(scene) + k;
      const double sigma = single.run_scene(scene, kPoint, e).peak_stress_MPa;
      const std::string want = std::string(cal::scene_name(scene)) + " seed " +
                               std::to_string(*e.seed) + ": " + cal::formatted(sigma, "%.4g") +
                               " MPa";
      EXPECT_EQ(std::count_if(lines.begin(), lines.end(),
                              [&](const std::string& l) { return l.find(want) != l.npos; }),
                1)
          << want;
    }
  lines.clear();
  cal::SceneEdit c, b;
  c.seed = 5;
  b.seed = 5;
  ASSERT_TRUE(f.with_base_edits(c, b, 2)(kPoint, true, false).ok);
  EXPECT_EQ(lines.size(), 2u);
  // Unset: silent.
  lines.clear();
  ASSERT_TRUE(tiny_forward(2)(kPoint, true, false).ok);
  EXPECT_TRUE(lines.empty());
}

// A perfect lattice repeats itself: realizations > 1 on it is refused, naming the key.
TEST(Realizations, NeedSamplesThatDifferBySeed) {
  try {
    cal::DemForward({cal::default_compression_path(), {}}, {cal::default_bending_path(), {}}, {},
                    2);
    FAIL() << "accepted realizations on a perfect lattice";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(e.key, "realizations");
    EXPECT_NE(std::string(e.what()).find("random"), std::string::npos) << e.what();
  }
}

// Targets that an ensemble's own means meet exactly.
cal::Targets targets_of(const Strengths& s) {
  cal::Targets t;
  t.sigma_c_MPa = s.sigma_c_MPa;
  t.sigma_f_MPa = s.sigma_f_MPa;
  return t;
}

// Validation on fresh seeds starts after the fit's seeds: other samples, other strengths; at
// offset 0 it is the fit's own ensemble again, bit for bit.
TEST(FreshSeeds, AreSeedsTheFitNeverRan) {
  const cal::DemForward fit = tiny_forward(2);
  const Strengths own = fit(kPoint, true, true);
  ASSERT_TRUE(own.ok) << own.message;
  const cal::Targets t = targets_of(own);
  const cal::FreshSeedCheck same = cal::fresh_seed_check(fit, kPoint, t, 2, 0);
  EXPECT_EQ(same.strengths.sigma_c_MPa, own.sigma_c_MPa);
  EXPECT_EQ(same.strengths.sigma_f_MPa, own.sigma_f_MPa);
  EXPECT_TRUE(same.agrees);
  const cal::FreshSeedCheck fresh = cal::fresh_seed_check(fit, kPoint, t, 2, 2);
  ASSERT_TRUE(fresh.strengths.ok) << fresh.strengths.message;
  EXPECT_EQ(fresh.first_seed_c, fit.base_seed(cal::SceneKind::Compression) + 2);
  EXPECT_EQ(fresh.first_seed_f, fit.base_seed(cal::SceneKind::Bending) + 2);
  EXPECT_NE(fresh.strengths.sigma_c_MPa, own.sigma_c_MPa);
  EXPECT_NE(fresh.strengths.sigma_f_MPa, own.sigma_f_MPa);
  // The allowance is max(3 %, 2 sem / target).
  EXPECT_DOUBLE_EQ(fresh.allowed_c,
                   std::max(0.03, 2 * fresh.strengths.sigma_c_sem_MPa / own.sigma_c_MPa));
  EXPECT_EQ(fresh.agrees,
            std::abs(fresh.err_c) <= fresh.allowed_c && std::abs(fresh.err_f) <= fresh.allowed_f);
}

// The fit's own means carry its sampling error: a fresh mean may differ from the target by the
// two standard errors in quadrature, so the allowance is max(3 %, 2 hypot(sem, sem_fit) / target).
TEST(FreshSeeds, AllowForTheFitsOwnStandardError) {
  EXPECT_DOUBLE_EQ(cal::fresh_seed_allowance(0.03, 0.04, 1.0, 0.03), 0.1);
  EXPECT_DOUBLE_EQ(cal::fresh_seed_allowance(0.03, 0.0, 2.0, 0.01), 0.03);
  EXPECT_DOUBLE_EQ(cal::fresh_seed_allowance(0.001, 0.001, 1.0, 0.03), 0.03);    // the tolerance
  EXPECT_DOUBLE_EQ(cal::fresh_seed_allowance(cal::kNaN, 0.5, 1.0, 0.03), 0.03);  // one run
  const cal::DemForward fit = tiny_forward(2);
  const Strengths own = fit(kPoint, true, true);
  ASSERT_TRUE(own.ok) << own.message;
  const cal::Targets t = targets_of(own);
  const cal::FitSems sems = cal::fit_sems(own);
  EXPECT_EQ(sems.sigma_c, own.sigma_c_sem_MPa);
  EXPECT_EQ(sems.sigma_f, own.sigma_f_sem_MPa);
  EXPECT_EQ(sems.sigma_confined, 0);  // the confined prism did not run
  const cal::FreshSeedCheck alone = cal::fresh_seed_check(fit, kPoint, t, 2, 2);
  const cal::FreshSeedCheck both =
      cal::fresh_seed_check(fit, kPoint, t, 2, 2, cal::kFreshSeedTolerance, {}, sems);
  EXPECT_EQ(both.err_c, alone.err_c);  // the same fresh runs
  EXPECT_DOUBLE_EQ(
      both.allowed_c,
      std::max(0.03, 2 * std::hypot(both.strengths.sigma_c_sem_MPa, own.sigma_c_sem_MPa) /
                         own.sigma_c_MPa));
  EXPECT_GE(both.allowed_f, alone.allowed_f);
  EXPECT_NE(cal::fresh_seed_json(both).str().find("\"fit_sem_MPa\""), std::string::npos);
}

// A stand-in ensemble: sigma_c = 4 sigma_n^b exactly, reported with a known standard error of
// `sem` (relative), sigma_f = 1.5 sigma_n^b exact.
cal::Forward noisy(double sem) {
  return [sem](const Point& p, bool, bool) {
    Strengths s;
    s.ok = true;
    s.sigma_c_MPa = 4 * p.sigma_n_MPa;
    s.sigma_f_MPa = 1.5 * p.sigma_n_MPa;
    s.realizations = 6;
    s.sigma_c_sem_MPa = sem * s.sigma_c_MPa;
    return s;
  };
}

cal::ParameterSpace sigma_n_only() {
  return cal::ParameterSpace({{cal::Param::SigmaN, 0.1, 2.0, 0.3, true, false, 0},
                              {cal::Param::Alpha, 0, 0, 0, false, true, 1.0},
                              {cal::Param::MuB, 0, 0, 0, false, true, 0.0}});
}

// A target counts as reached within max(tolerance, 2 sem): a point 3 % off with a 2 % standard
// error is reached at a 1 % tolerance; exact strengths 3 % off are not.
TEST(NoiseAwareStop, ReachedWithinTwiceTheStandardError) {
  cal::Targets t;
  t.sigma_c_MPa = 4.0;
  cal::Objective noisy_obj(noisy(0.02), sigma_n_only(), t);
  cal::Objective exact_obj(noisy(0.0), sigma_n_only(), t);
  const double u = sigma_n_only().to_unit({1.03, 1.03, 0}).front();
  const cal::Evaluation a = noisy_obj.evaluate({u});
  const cal::Evaluation b = exact_obj.evaluate({u});
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_NEAR(a.residuals[0], 0.03, 1e-9);
  ASSERT_EQ(a.noise.size(), 1u);
  EXPECT_NEAR(a.noise[0], 2 * 0.02 * 1.03, 1e-12);  // 2 sem / target
  EXPECT_TRUE(cal::within_tolerance(a, 0.01));
  EXPECT_FALSE(cal::within_tolerance(b, 0.01));
}

// A resumed calibration judges a journalled ensemble point by its noise, as the first run did:
// the journal keeps the standard errors and CVs, and the preloaded point carries the same
// noise (so a point 3 % off with a 2 % sem is still reached at a 1 % tolerance).
TEST(NoiseAwareStop, AJournalledPointKeepsItsNoise) {
  namespace fs = std::filesystem;
  cal::Targets t;
  t.sigma_c_MPa = 4.0;
  const cal::ParameterSpace space = sigma_n_only();
  const fs::path path = fs::temp_directory_path() / "icedem_test_journal_noise.h5";
  const std::vector<double> u = {space.to_unit({1.03, 1.03, 0}).front()};
  cal::Objective first(noisy(0.02), space, t);
  const cal::Evaluation run = first.evaluate(u);
  {
    cal::JournalFile j(path.string(), space, t, "noise-test", {}, /*restart=*/true);
    j.append(run, 0);
  }
  const cal::JournalFile j(path.string(), space, t, "noise-test", {}, /*restart=*/false);
  const std::vector<cal::Evaluation> rows = j.evaluations();
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].strengths.realizations, 6);
  EXPECT_EQ(rows[0].strengths.sigma_c_sem_MPa, run.strengths.sigma_c_sem_MPa);
  EXPECT_TRUE(std::isnan(rows[0].strengths.sigma_f_sem_MPa));
  cal::Objective resumed(noisy(0.0), space, t);  // would give no noise if it ran again
  resumed.preload(rows);
  const cal::Evaluation e = resumed.evaluate(u);
  EXPECT_EQ(resumed.runs(), 0);  // the journalled point, not a new run
  ASSERT_EQ(e.noise.size(), 1u);
  EXPECT_EQ(e.noise[0], run.noise[0]);
  EXPECT_TRUE(cal::within_tolerance(e, 0.01));
  fs::remove(path);
}

// Noise coarser than 5 % of a target is no calibration: the warning names the strength.
TEST(NoiseAwareStop, WarnsWhenTheNoiseIsCoarserThanFivePerCent) {
  cal::Targets t;
  t.sigma_c_MPa = 4.0;
  t.sigma_f_MPa = 1.0;
  Strengths s = noisy(0.01)({1.0, 1.0, 0}, true, true);
  EXPECT_EQ(cal::noise_warning(s, t), "");
  s.sigma_f_sem_MPa = 0.03;  // 2 sem = 6 % of sigma_f's target
  const std::string w = cal::noise_warning(s, t);
  EXPECT_NE(w.find("sigma_f: 2 sem = 6.0 %"), std::string::npos) << w;
  EXPECT_EQ(w.find("sigma_c"), std::string::npos) << w;
}

// An optimiser on the noisy stand-in stops at the first point within the noise: no more runs
// than on the exact one, and the stop is a convergence.
TEST(NoiseAwareStop, TheOptimiserDoesNotChaseTheNoise) {
  cal::Targets t;
  t.sigma_c_MPa = 4.0;
  for (const std::string method : {"bobyqa", "ceres-lm"}) {
    cal::Objective with_noise(noisy(0.03), sigma_n_only(), t);
    cal::Objective without(noisy(0.0), sigma_n_only(), t);
    cal::FitOptions o;
    o.max_evaluations = 60;  // the budget and step this test was written for
    o.fd_step = 0.03;
    o.method = *cal::parse_method(method);
    o.rel_tolerance = 0.001;
    o.sensitivity = false;
    const cal::FitResult n = cal::fit(with_noise, o);
    const cal::FitResult e = cal::fit(without, o);
    EXPECT_TRUE(n.converged) << method << ": " << n.stop_reason;
    EXPECT_TRUE(e.converged) << method << ": " << e.stop_reason;
    EXPECT_LT(std::abs(n.residuals[0]), 2 * 0.03 * 1.1) << method;
    EXPECT_LE(n.evaluations, e.evaluations) << method;
  }
}

// A difference across the stencil that is within the centre's noise measured noise: the step
// doubles. A slope well above it keeps the step.
TEST(NoiseAwareDifference, TheStepWidensUntilTheChangeIsAboveTheNoise) {
  cal::Targets t;
  t.sigma_c_MPa = 4.0;
  // sigma_n^b on a log axis over 0.1-2 MPa: 2 h = 0.06 of the box moves sigma_c by ~18 %.
  cal::Objective steep(noisy(0.02), sigma_n_only(), t);
  const cal::Stencil s = cal::central_difference(steep, {0.5}, 0.03, 1);
  ASSERT_TRUE(s.ok);
  EXPECT_EQ(steep.runs(), 3);  // centre and one pair
  // With a 20 % sem (2 sem = 18 % of the target at the centre) the changes across 0.06 and 0.12
  // (8 % and 16 %) are within the noise: the step doubles twice, to a 0.24 span (32 %).
  cal::Objective flat(noisy(0.2), sigma_n_only(), t);
  const cal::Stencil w = cal::central_difference(flat, {0.5}, 0.03, 1);
  ASSERT_TRUE(w.ok);
  EXPECT_EQ(flat.runs(), 7);  // the centre and the pairs at h = 0.03, 0.06 and 0.12
  EXPECT_FALSE(cal::step_below_noise(w, 0.24));
  EXPECT_TRUE(cal::step_below_noise(w, 0.12));
}

// A packing is built once per spec and seed: the second request is the same packing, and a
// simulation on it is bit for bit the one on a fresh build.
TEST(PackingCache, BuildsOncePerSeedAndChangesNothing) {
  dem::clear_packing_cache();
  dem::RandomPackingSpec spec;
  spec.box = dem::Vec3(0.048, 0.048, 0.072);
  spec.d_min = 0.0096;
  spec.d_max = 0.0144;
  spec.seed = 7;
  const dem::RandomPacking a = dem::pack_random_cached(spec);
  const dem::RandomPacking b = dem::pack_random_cached(spec);
  spec.seed = 8;
  const dem::RandomPacking c = dem::pack_random_cached(spec);
  const dem::PackingCacheStats st = dem::packing_cache_stats();
  EXPECT_EQ(st.builds, 2);
  EXPECT_EQ(st.hits, 1);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.radius, b.radius);
  EXPECT_NE(a.x, c.x);

  const cal::DemForward f = tiny_forward(1);
  const io::RunConfig cfg = f.config(cal::SceneKind::Compression, kPoint);
  dem::clear_packing_cache();
  const dem::Result first = dem::simulate(cfg.scene, cfg.material, cfg.run);
  const dem::Result again = dem::simulate(cfg.scene, cfg.material, cfg.run);
  EXPECT_EQ(dem::packing_cache_stats().hits, 1);
  EXPECT_EQ(first.peak_stress, again.peak_stress);
  EXPECT_EQ(first.steps, again.steps);
  dem::set_packing_cache_capacity(0);
  const dem::Result uncached = dem::simulate(cfg.scene, cfg.material, cfg.run);
  dem::set_packing_cache_capacity(64);
  EXPECT_EQ(first.peak_stress, uncached.peak_stress);
}

}  // namespace

namespace {

// The default method on the tiny random ensemble, mu_b = 0, alpha free, 4 realizations (the
// seeds common to every point), from Eqs. 12-14 and alpha's initial 0.5.
cal::CalibrationOutcome tiny_calibration(double sigma_c, double sigma_f) {
  cal::CalibrationConfig c;
  c.set = kTiny;
  c.realizations = 4;
  c.fix = cal::Fix::MuB;
  c.fix_value = 0.0;
  c.sensitivity = false;
  c.sigma_c_MPa = sigma_c;
  c.sigma_f_MPa = sigma_f;
  return cal::run_calibration(c, cal::make_forward(c), nullptr);
}

}  // namespace

// The stop rule accepts each strength within max(tol, 2 sem) (calibrate/problem/noise.cpp): the
// prism's 2 sem is 5-8 % of sigma_c at 4 seeds, the beam's below 0.4 % of sigma_f, so sigma_n^b is
// set to put sigma_f within 1 % and leave sigma_c the noise's room. Ratios 0.2 and 0.22 lie
// beside the start (alpha 0.6-0.7): at most 4 ensemble evaluations. Ratios 0.25 and 0.3 lie past
// a plateau of the ratio (0.228-0.236 for alpha 0.79-1.26) on which the secant in alpha sees
// almost no slope and oversteps: reached, in at most 7 (docs/validation.md 17).
TEST(EnsembleCalibration, TheDefaultMethodReachesReachableTargetsInFewEvaluations) {
  struct Case {
    double c, f;
    int max_evaluations;
  };
  for (const Case k :
       {Case{0.3, 1.5, 4}, Case{0.4, 1.8, 4}, Case{0.5, 2.0, 7}, Case{0.6, 2.0, 7}}) {
    const cal::CalibrationOutcome o = tiny_calibration(k.c, k.f);
    EXPECT_EQ(o.method, cal::Method::Scaling);
    EXPECT_EQ(o.status, cal::Verdict::Converged) << k.c << ", " << k.f << ": " << o.reason;
    EXPECT_LE(o.evaluations, k.max_evaluations) << k.c << ", " << k.f;
    ASSERT_FALSE(o.history.empty());
    for (const cal::Evaluation& e : o.history) EXPECT_EQ(e.strengths.realizations, 4);
    std::printf("[ ensemble ] sigma_c %.2f, sigma_f %.2f MPa: %d ensemble evaluations\n", k.c, k.f,
                o.evaluations);
  }
}
