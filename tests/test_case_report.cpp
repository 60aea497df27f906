// The tables of a case study (study/case_report.h) from made-up runs, against closed forms: the
// mean and sample standard deviation of a case's replicates, the change against the group's
// reference case (not its first case), the section means, and the size laws through two sizes
// (sigma(D) = sigma_inf (1 + c D) and sigma = k D^p pass through both points exactly); the JSON
// keys; and the bad-input classification of io::is_bad_input and io::opened_output's messages.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "dem/params.h"
#include "io/errors.h"
#include "io/output_lock.h"
#include "io/schema.h"
#include "io/table_file.h"
#include "study/case_report.h"

namespace {

study::CaseResult made_up(std::vector<double> values, double diameter_mm) {
  study::CaseResult r;
  r.values_MPa = values;
  r.diameter_mm = diameter_mm;
  for (double v : values) {
    r.steps.push_back(100);
    r.wall_s.push_back(1);
    r.cpu_s.push_back(0.5);
    r.sections["nominal"].push_back(2 * v);
  }
  return r;
}

study::CaseStudy two_sizes() {
  study::CaseStudy s;
  s.name = "made-up";
  s.description = "two sizes";
  s.size_law = true;
  s.cases = {{"compression", "D 20 mm", "compression", {}, false},
             {"compression", "D 10 mm", "compression", {}, true}};
  return s;
}

TEST(CaseReport, StatisticsAreTheClosedFormsAgainstTheReferenceCase) {
  const study::CaseStudy s = two_sizes();
  const std::vector<study::CaseResult> results = {made_up({1.0, 3.0}, 20), made_up({4.0}, 10)};
  const study::CaseReport r = study::case_report(s, s.cases, results, 2);
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(r.rows[0].mean_MPa, 2.0);
  EXPECT_DOUBLE_EQ(r.rows[0].std_MPa, std::sqrt(2.0));  // sample sd of {1, 3}
  EXPECT_DOUBLE_EQ(r.rows[1].std_MPa, 0.0);             // one replicate: no scatter
  // The reference is the case marked so (the second), not the group's first.
  EXPECT_DOUBLE_EQ(r.rows[0].relative, 2.0 / 4.0 - 1);
  EXPECT_DOUBLE_EQ(r.rows[1].relative, 0.0);
  EXPECT_DOUBLE_EQ(r.rows[0].section_means.at("nominal"), 4.0);
  EXPECT_DOUBLE_EQ(r.rows[0].steps, 100);
}

TEST(CaseReport, TwoSizesGiveExactLinearAndPowerLaws) {
  const study::CaseStudy s = two_sizes();
  const std::vector<study::CaseResult> results = {made_up({2.0}, 20), made_up({3.0}, 10)};
  const study::CaseReport r = study::case_report(s, s.cases, results, 1);
  ASSERT_EQ(r.size_laws.size(), 1u);  // only the nominal rule has sections here
  const study::SizeLaw& law = r.size_laws[0];
  // sigma = 2 * value: 4 MPa at D 20 mm, 6 MPa at D 10 mm; the coarsest first.
  EXPECT_EQ(law.sizes, 2u);
  EXPECT_DOUBLE_EQ(law.coarsest_MPa, 4.0);
  EXPECT_DOUBLE_EQ(law.finest_MPa, 6.0);
  // The line through (20, 4) and (10, 6): slope -0.2, intercept 8; c = slope / intercept.
  EXPECT_NEAR(law.sigma_inf_MPa, 8.0, 1e-12);
  EXPECT_NEAR(law.c_per_mm, -0.2 / 8.0, 1e-12);
  EXPECT_NEAR(law.max_relative_residual, 0.0, 1e-12);
  EXPECT_NEAR(law.p, std::log(4.0 / 6.0) / std::log(20.0 / 10.0), 1e-12);
  const std::string json = study::case_report_json(r).str();
  for (const char* key : {"\"study\": \"made-up\"", "\"cases\": [", "\"size_laws\": [",
                          "\"relative_to_reference\"", "\"sections\": {\"nominal\": "})
    EXPECT_NE(json.find(key), std::string::npos) << key;
}

TEST(CaseReport, SelectionRefusesWhatMatchesNothingOrIsOutOfRange) {
  const study::CaseStudy s = study::find_case_study("quasi-static");
  EXPECT_THROW(study::select_cases(s, "no such group", {}, {}), io::ConfigError);
  EXPECT_THROW(study::select_cases(s, "", {}, {"material.mu_b=-1"}), io::ConfigError);
  EXPECT_EQ(study::select_cases(s, "compression speed", {}, {}).size(), 4u);
  EXPECT_THROW(study::find_case_study("no-such-study"), io::ConfigError);
}

TEST(BadInput, TheLibraryErrorsOfBadInputAndNothingElse) {
  EXPECT_TRUE(io::is_bad_input(io::ConfigError("f.toml", "k", "bad")));
  dem::Range allowed;
  allowed.lo = 0;
  allowed.hi = 10;
  EXPECT_TRUE(io::is_bad_input(dem::ParameterError("material.mu_b", -1, allowed)));
  EXPECT_TRUE(io::is_bad_input(io::TableMismatch("another problem")));
  EXPECT_TRUE(io::is_bad_input(io::TableDamaged("torn")));
  EXPECT_TRUE(io::is_bad_input(io::OutputBusy("busy")));
  EXPECT_FALSE(io::is_bad_input(std::runtime_error("disk full")));
  EXPECT_FALSE(io::is_bad_input(io::OutputError("calibrate: --out: disk full")));
}

TEST(BadInput, AnOpenedOutputNamesWhereItFailed) {
  const auto fail = [](auto error) { return [error]() -> int { throw error; }; };
  try {
    io::opened_output("calibrate: --out", fail(io::TableMismatch("of another problem")));
    FAIL() << "no throw";
  } catch (const io::TableMismatch& e) {
    EXPECT_STREQ(e.what(), "calibrate: --out: of another problem");
  }
  try {
    io::opened_output("sweep: --out", fail(io::OutputBusy("x.h5 is being written")));
    FAIL() << "no throw";
  } catch (const io::OutputBusy& e) {
    EXPECT_STREQ(e.what(), "sweep: --out x.h5 is being written");
  }
  try {
    io::opened_output("validate: --journal", fail(std::runtime_error("disk full")));
    FAIL() << "no throw";
  } catch (const io::OutputError& e) {
    EXPECT_STREQ(e.what(), "validate: --journal: disk full");
  }
  EXPECT_EQ(io::opened_output("x", [] { return 7; }), 7);
}

}  // namespace
