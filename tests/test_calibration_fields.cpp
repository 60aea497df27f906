// The output schema of a calibration (cal::result_fields, calibrate/calibration_result.h)
// against the CalibrationResult itself: the result JSON's top-level keys are the table's JSON
// keys that apply, in the table's order; each plain value is the member's; the /result attributes
// are the members' verdict, status and method; the text report shows every key the table gives
// words, with its value. The expected values are written here from the
// members, not from the table, so a wrong getter, key or condition fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "calibrate/workflow/calibration_result.h"
#include "calibrate/workflow/calibration_text.h"

namespace {

// The top-level keys of a JSON object, in order (strings and nesting skipped).
std::vector<std::string> top_keys(const std::string& j) {
  std::vector<std::string> keys;
  int depth = 0;
  bool expect_key = false;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const char c = j[i];
    if (c == '"') {
      std::size_t end = i + 1;
      while (j[end] != '"') end += j[end] == '\\' ? 2 : 1;
      if (depth == 1 && expect_key) keys.push_back(j.substr(i + 1, end - i - 1));
      expect_key = false;
      i = end;
    } else if (c == '{' || c == '[') {
      expect_key = c == '{' && ++depth == 1;
      if (c == '[') ++depth;
    } else if (c == '}' || c == ']') {
      --depth;
    } else if (c == ',' && depth == 1) {
      expect_key = true;
    }
  }
  return keys;
}

// A fitted, infeasible result with replicas, a journal and a sensitivity, every plain value its
// own.
cal::CalibrationResult distinct_result() {
  cal::CalibrationResult r;
  r.config.method = cal::Method::Bobyqa;
  r.config.start = cal::StartRule::Paper;
  r.config.replica_dt_fractions = {0.1, 0.05};
  r.targets.sigma_c_MPa = 3.1, r.targets.sigma_f_MPa = 1.25;
  cal::CalibrationOutcome& o = r.outcome;
  o.feasible = false, o.reachable = true, o.identifiable = false;
  o.status = cal::Verdict::Stalled;
  o.reason = "stalled near the bound";
  o.fit.converged = true;
  o.fit.free_names = {"sigma_n_MPa", "mu_b"};
  o.fit.residual_names = {"sigma_c", "sigma_f"};
  o.fit.parameters = {{"sigma_n_MPa", 0.43}, {"mu_b", 0.23}};
  o.fit.point.sigma_n_MPa = 0.43, o.fit.point.sigma_s_MPa = 0.43, o.fit.point.mu_b = 0.23;
  o.fit.strengths.sigma_c_MPa = 3.07, o.fit.strengths.sigma_f_MPa = 1.249;
  o.fit.identifiability = "two of three";
  o.fit.jacobian = Eigen::MatrixXd::Identity(2, 2);
  o.fit.jacobian_physical = 2 * Eigen::MatrixXd::Identity(2, 2);
  o.fit.singular_values = Eigen::VectorXd::Ones(2);
  o.fit.parameter_sigma = {0.04, 0.07};
  o.fit.stencil = cal::SensitivityStencil::ScalingLaw;
  o.evaluations = 11, o.start_evaluations = 3, o.search_evaluations = 8;
  o.sensitivity_evaluations = 4, o.reused = 2, o.evaluations_to_tolerance = 9;
  o.wall_s = 28.5, o.wall_to_tolerance = 20.25, o.total_wall_s = 46.75;
  o.run_overrides = {"material.sigma_n_MPa=0.43", "material.mu_b=0.23"};
  r.out = "calibration.h5";
  return r;
}

// `"key": value` as io::Json writes the member's value.
template <class T>
std::string entry(const std::string& key, const T& v) {
  const std::string s = io::Json().add(key, v).str();
  return s.substr(1, s.size() - 2);
}

TEST(CalibrationFields, JsonKeysAreTheTablesInOrder) {
  const cal::CalibrationResult r = distinct_result();
  const std::vector<std::string> want = {"feasible",
                                         "status",
                                         "reason",
                                         "converged",
                                         "reachable",
                                         "identifiable",
                                         "targets",
                                         "constraint",
                                         "method",
                                         "start",
                                         "start_table",
                                         "free",
                                         "parameters",
                                         "achieved",
                                         "relative_error",
                                         "nearest_reachable",
                                         "evaluations",
                                         "start_evaluations",
                                         "search_evaluations",
                                         "sensitivity_evaluations",
                                         "reused_evaluations",
                                         "evaluations_to_tolerance",
                                         "wall_s",
                                         "wall_to_tolerance_s",
                                         "total_wall_s",
                                         "first_guess",
                                         "sensitivity",
                                         "sensitivity_stencil",
                                         "uncertainty",
                                         "identifiability",
                                         "run_overrides",
                                         "replica_dt_fractions",
                                         "compression_config",
                                         "bending_config",
                                         "out"};
  EXPECT_EQ(top_keys(cal::result_json(r).str()), want);
  // Without a fit: the fit's objects are empty and nothing conditional on it is there.
  cal::CalibrationResult bare;
  const std::string j = cal::result_json(bare).str();
  EXPECT_NE(j.find("\"parameters\": {}, \"achieved\": {}, \"relative_error\": {}"),
            std::string::npos)
      << j;
  for (const char* absent : {"nearest_reachable", "sensitivity", "replica_dt_fractions", "out"})
    EXPECT_EQ(j.find(std::string("\"") + absent + "\""), std::string::npos) << absent;
}

TEST(CalibrationFields, PlainValuesAreTheMembers) {
  const cal::CalibrationResult r = distinct_result();
  const cal::CalibrationOutcome& o = r.outcome;
  const std::string j = cal::result_json(r).str();
  for (const std::string& e : {entry("feasible", false),
                               entry("status", std::string("stalled")),
                               entry("reason", o.reason),
                               entry("converged", true),
                               entry("reachable", true),
                               entry("identifiable", false),
                               entry("method", std::string("bobyqa")),
                               entry("start", std::string("paper")),
                               entry("start_table", false),
                               entry("free", o.fit.free_names),
                               entry("evaluations", 11),
                               entry("start_evaluations", 3),
                               entry("search_evaluations", 8),
                               entry("sensitivity_evaluations", 4),
                               entry("reused_evaluations", 2),
                               entry("evaluations_to_tolerance", 9),
                               entry("wall_s", 28.5),
                               entry("wall_to_tolerance_s", 20.25),
                               entry("total_wall_s", 46.75),
                               entry("sensitivity_stencil", std::string("scaling_law")),
                               entry("identifiability", o.fit.identifiability),
                               entry("run_overrides", o.run_overrides),
                               entry("replica_dt_fractions", r.config.replica_dt_fractions),
                               entry("compression_config", cal::compression_path(r.config)),
                               entry("bending_config", cal::bending_path(r.config)),
                               entry("out", r.out)})
    EXPECT_NE(j.find(e), std::string::npos) << e << "\nin " << j;
}

TEST(CalibrationFields, RecordAttributesAreTheVerdictStatusAndMethod) {
  cal::CalibrationResult r = distinct_result();
  const std::map<std::string, std::string> want = {
      {"feasible", "false"}, {"status", "stalled"}, {"method", "bobyqa"}};
  EXPECT_EQ(cal::record_attributes(r), want);
  EXPECT_EQ(cal::result_record(r).attributes, want);
  r.outcome.feasible = true;
  EXPECT_EQ(cal::record_attributes(r).at("feasible"), "true");
}

// "label value" heading a line of the report, or ", label value" after another.
bool shows(const std::string& text, std::string_view label, const std::string& value) {
  std::string head = "  " + std::string(label);
  head.resize(std::max<std::size_t>(head.size() + 2, 2 + io::TextLines::kLabelWidth), ' ');
  return text.find("\n" + head + value) != std::string::npos ||
         text.find(", " + std::string(label) + " " + value) != std::string::npos;
}

// The table drives the report: each key with words and a value is in it, an object's lines as its
// row writes them; the keys left out are the few that show elsewhere.
TEST(CalibrationText, EveryKeyWithAValueIsInTheReport) {
  const cal::CalibrationResult r = distinct_result();
  const std::string report = cal::result_report(r);
  const std::string title = report.substr(0, report.find('\n'));
  int shown = 0;
  std::vector<std::string> unlabelled;
  for (const cal::CalibrationField& f : cal::result_fields()) {
    if (f.text.label.empty()) {
      unlabelled.emplace_back(f.key);
      continue;
    }
    if (!f.there(r)) continue;
    if (f.text.lines) {
      io::TextLines own;
      f.text.lines(own, r);
      if (own.str().empty()) continue;
      EXPECT_NE(report.find(own.str()), std::string::npos) << f.key << " in\n" << report;
      ++shown;
      continue;
    }
    const std::string v = cal::field_text(f, r);
    if (v.empty()) continue;
    ++shown;
    if (f.text.title)
      EXPECT_NE(title.find(std::string(f.text.label) + " " + v), std::string::npos) << f.key;
    else
      EXPECT_TRUE(shows(report, f.text.label, v)) << f.key << " in\n" << report;
  }
  EXPECT_GE(shown, 30);
  const std::vector<std::string> elsewhere = {"nearest_reachable", "compression_config",
                                              "bending_config",    "history",
                                              "result_toml",       "report"};
  EXPECT_EQ(unlabelled, elsewhere);
}

TEST(CalibrationText, PlainValuesReadAsAUserReadsThem) {
  const std::string report = cal::result_report(distinct_result());
  EXPECT_EQ(report.rfind("calibration of (sigma_c 3.1 MPa, sigma_f 1.25 MPa), constraint ", 0), 0u)
      << report;
  for (const char* line : {
           "\n  feasible         no, status stalled\n",
           "\n  reason           stalled near the bound\n",
           "\n  converged        yes, reachable yes, identifiable no\n",
           "\n  free             sigma_n_MPa, mu_b\n",
           "\n  relative error   sigma_c -0.97 %, sigma_f -0.08 %, ratio -0.89 %\n",
           "\n  evaluations      11, start 3, search 8, sensitivity 4, reused 2, first within "
           "tolerance 9\n",
           "\n  wall time        28.5 s, to tolerance 20.2 s, with the sensitivity 46.8 s\n",
           "\n  uncertainty      1-sigma sigma_n_MPa 0.04, mu_b 0.07 at 10 % target scatter\n",
           "\n  mean over dt_fraction  0.1, 0.05\n",
           "\n  result           calibration.h5\n",
       })
    EXPECT_NE(report.find(line), std::string::npos) << line << "in\n" << report;
}

TEST(CalibrationText, AResultWithoutAFitHasNoFitLines) {
  const std::string report = cal::result_report(cal::CalibrationResult{});
  for (const char* absent :
       {"sigma_n^b", "relative error", "\n  sensitivity ", "reproduce", "result "})
    EXPECT_EQ(report.find(absent), std::string::npos) << absent << " in\n" << report;
  EXPECT_NE(report.find("\n  evaluations      0, start 0"), std::string::npos) << report;
}

}  // namespace
