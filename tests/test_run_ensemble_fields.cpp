// The keys `icedem run --repeat N` and `--realizations N` add
// (calibrate/dem/run_ensemble_fields.h): the JSON is the contract's, written here from the
// statistics by hand, so a wrong key, order or condition fails; the summary line shows every key
// the table gives words, with its value, and one run adds nothing.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "calibrate/dem/run_ensemble_fields.h"

namespace {

std::vector<dem::Result> runs_of(const std::vector<double>& peaks_MPa) {
  std::vector<dem::Result> runs(peaks_MPa.size());
  for (std::size_t k = 0; k < runs.size(); ++k) runs[k].peak_stress = peaks_MPa[k] * 1e6;
  return runs;
}

TEST(RunEnsembleFields, JsonIsTheContract) {
  const std::vector<double> values = {2.0, 2.5, 2.25};
  const cal::EnsembleStats s = cal::ensemble_stats(values);
  cal::RunEnsembleOptions real;
  real.realizations = 3;
  io::Json got;
  cal::add_ensemble_keys(got, runs_of(values), real);
  io::Json want;
  want.add("peak_stress_sd_MPa", s.sd)
      .add("peak_stress_sem_MPa", s.sem)
      .add("realizations", 3)
      .add("peak_stress_cv", s.cv)
      .add("field_cv", std::vector<double>{cal::kFieldScatterCvLow, cal::kFieldScatterCvHigh})
      .add("repeat", io::Json()
                         .add("n", 3)
                         .add("mean_MPa", s.mean)
                         .add("std_MPa", s.sd)
                         .add("values_MPa", values));
  EXPECT_EQ(got.str(), want.str());

  cal::RunEnsembleOptions repeat;
  repeat.repeat = 3;
  io::Json r;
  cal::add_ensemble_keys(r, runs_of(values), repeat);
  EXPECT_EQ(r.str(), "{\"repeat\": " + want.str().substr(want.str().find("{\"n\"")));

  io::Json one;
  cal::add_ensemble_keys(one, runs_of({2.0}), cal::RunEnsembleOptions{});
  EXPECT_EQ(one.str(), "{}");
}

TEST(RunEnsembleFields, TheSummaryLineShowsEveryKeyWithWords) {
  cal::RunEnsembleOptions o;
  o.realizations = 3;
  const cal::EnsembleRuns e = cal::ensemble_runs(runs_of({2.0, 2.5, 2.25}), o);
  const std::string text = cal::ensemble_text(e);
  EXPECT_EQ(text,
            "  seeds            3, mean 2.25 MPa, std 0.25 MPa, sem 0.144 MPa, seed-to-seed CV "
            "11 %, field tests of sea ice 15, 30 %\n");
  int labelled = 0;
  for (const cal::EnsembleField& f : cal::ensemble_fields()) {
    if (f.label.empty()) continue;
    ++labelled;
    EXPECT_NE(text.find(std::string(f.label) + " "), std::string::npos) << f.key;
  }
  EXPECT_GE(labelled, 6);
  EXPECT_EQ(cal::ensemble_text(cal::ensemble_runs(runs_of({2.0}), {})), "");
}

}  // namespace
