// A random packing's trials as people read them (calibrate/dem/packing_lines.h): the line, the
// rate limit (first, last, long trials, else one an interval), and the calibration's forward
// model reporting each run's packing with its scene and seed (DemForward::set_packing_progress,
// the modulus fit through load_problem), with strengths the same bit for bit as without it.
#include <gtest/gtest.h>

#include <algorithm>
#include <mutex>
#include <string>
#include <vector>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/dem/packing_lines.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/calibration_problem.h"
#include "dem/packing_cache.h"
#include "tests/small_scenes.h"

namespace {

using dem::PackingTrial;
using dem::TrialState;

PackingTrial trial(int n, TrialState state, double trial_s = 0, bool last = false) {
  PackingTrial t;
  t.trial = n;
  t.draw_fraction = 0.6125;
  t.fire_iterations = 1386;
  t.state = state;
  t.densest_relaxed = 0.6;
  t.last = last;
  t.trial_s = trial_s;
  return t;
}

TEST(PackingLines, SayTheTrialItsDrawItsIterationsAndHowItEnded) {
  EXPECT_EQ(cal::packing_line("calibrate: compression seed 3", trial(2, TrialState::Relaxed)),
            "calibrate: compression seed 3: packing trial 2: draw 0.6125, relaxed in 1,386 FIRE "
            "iterations");
  EXPECT_EQ(cal::packing_line("x", trial(4, TrialState::Jammed, 0, true)),
            "x: packing trial 4: draw 0.6125, jammed after 1,386 FIRE iterations; packed at draw "
            "0.6000");
  EXPECT_EQ(cal::packing_line("x", trial(5, TrialState::Quenching, 0, true)),
            "x: packing trial 5: draw 0.6125, quenching, 1,386 FIRE iterations so far");
}

// Within one interval only the first trial's end, a trial that took the interval or longer, and
// the last trial pass; the quench reports between them do not. An interval of 0 passes all.
TEST(PackingLines, TheLimiterPassesTheFirstTheLastAndTheLongTrials) {
  std::vector<int> passed;
  const dem::PackingHook hook = cal::rate_limited(
      [&](const PackingTrial& t) { passed.push_back(t.trial); }, /*interval_s=*/1e9);
  hook(trial(1, TrialState::Quenching));
  hook(trial(1, TrialState::Relaxed));
  hook(trial(2, TrialState::Quenching));
  hook(trial(2, TrialState::Jammed));
  hook(trial(3, TrialState::Relaxed, /*trial_s=*/2e9));
  hook(trial(4, TrialState::Quenching, 0, true));
  hook(trial(4, TrialState::Jammed, 0, true));
  EXPECT_EQ(passed, (std::vector<int>{1, 3, 4}));
  std::vector<int> all;
  const dem::PackingHook every =
      cal::rate_limited([&](const PackingTrial& t) { all.push_back(t.trial); }, 0);
  every(trial(1, TrialState::Quenching));
  every(trial(1, TrialState::Relaxed));
  every(trial(2, TrialState::Jammed));
  EXPECT_EQ(all, (std::vector<int>{1, 1, 2}));
  EXPECT_FALSE(cal::rate_limited({}));
  EXPECT_FALSE(cal::packing_lines("x", {}));
}

// Thread-safe collection of the lines (the two scenes of a point run on two threads).
struct Lines {
  std::mutex m;
  std::vector<std::string> lines;
  cal::LineSink sink() {
    return [this](const std::string& l) {
      std::lock_guard lock(m);
      lines.push_back(l);
    };
  }
  int count(const std::string& s) const {
    return static_cast<int>(std::count_if(lines.begin(), lines.end(), [&](const std::string& l) {
      return l.find(s) != std::string::npos;
    }));
  }
};

cal::DemForward tiny_forward(int realizations) {
  return cal::DemForward({cal::default_compression_path(), small_scenes::kTinyRandom},
                         {cal::default_bending_path(), small_scenes::kTinyRandom}, {},
                         realizations);
}

// Each random sample an evaluation packs says its first and last trial, labelled with its scene
// and seed; the lattice beam packs nothing; a packing the cache holds says nothing; a fresh-seed
// forward (with_base_edits) reports its own seeds. The strengths are the ones a forward without
// the hook computes from packings of its own, bit for bit.
TEST(PackingLines, TheForwardReportsEachRunsPackingAndKeepsItsStrengths) {
  const cal::Point p{0.5, 0.5, 0.1};
  dem::clear_packing_cache();
  Lines heard;
  cal::DemForward f = tiny_forward(2);
  f.set_packing_progress(cal::scene_packing_lines(heard.sink()));
  const cal::Strengths with = f.forward()(p, true, true);
  ASSERT_TRUE(with.ok) << with.message;
  for (const char* seed : {"compression seed 1: ", "compression seed 2: "}) {
    EXPECT_EQ(heard.count(std::string(seed) + "packing trial 1: draw 0.5000, relaxed in "), 1)
        << seed;
    EXPECT_EQ(heard.count(std::string(seed) + "packing trial "), 2) << seed;  // first and last
    EXPECT_EQ(heard.count(std::string(seed) + "packing trial ") -
                  heard.count(std::string(seed) + "packing trial 1: "),
              1)
        << seed;
  }
  EXPECT_EQ(heard.count("; packed at draw 0."), 2);
  EXPECT_EQ(heard.count("bending"), 0);
  EXPECT_EQ(heard.lines.size(), 4u);

  // The same evaluation from packings built without a hook: the same bits.
  dem::clear_packing_cache();
  const cal::Strengths without = tiny_forward(2)(p, true, true);
  ASSERT_TRUE(without.ok) << without.message;
  EXPECT_EQ(with.sigma_c_MPa, without.sigma_c_MPa);
  EXPECT_EQ(with.sigma_f_MPa, without.sigma_f_MPa);
  EXPECT_EQ(with.sigma_c_sem_MPa, without.sigma_c_sem_MPa);

  // Another point on the cached packings: no packing, no line.
  heard.lines.clear();
  ASSERT_TRUE(f({0.6, 0.5, 0.1}, true, false).ok);
  EXPECT_TRUE(heard.lines.empty()) << heard.lines.front();

  cal::SceneEdit c, b;
  c.seed = 7;
  b.seed = 7;
  const cal::DemForward fresh = f.with_base_edits(c, b, 1);
  ASSERT_TRUE(fresh(p, true, false).ok);
  EXPECT_EQ(heard.count("compression seed 7: packing trial 1: "), 1);
}

// The modulus fit runs before the calibration's forward exists for its callers: load_problem
// takes the packing progress so that the fit's first compression run reports its packing.
TEST(PackingLines, TheModulusFitOfLoadProblemReportsItsPacking) {
  dem::clear_packing_cache();
  cal::CalibrationConfig c;
  c.modulus_GPa = 4;
  c.sigma_c_MPa = 3;
  c.sigma_f_MPa = 1;
  c.set = small_scenes::kTinyRandom;
  c.set.push_back("imperfections.seed=11");
  Lines heard;
  const cal::Problem problem = cal::load_problem(c, {}, cal::scene_packing_lines(heard.sink()));
  ASSERT_TRUE(problem.modulus.has_value());
  EXPECT_EQ(heard.count("compression seed 11: packing trial 1: draw 0.5000, relaxed in "), 1)
      << (heard.lines.empty() ? "" : heard.lines.front());
}

}  // namespace
