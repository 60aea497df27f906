// The tables of `icedem study NAME` and icedem.study(NAME) from a case study's runs: per case the
// mean and scatter of its replicates and the change against its group's reference, the same peak
// loads through each section rule, and (for the particle-size study) a size law per scene and
// rule. The CLI prints them as markdown and CSV, both print them as JSON (case_report_json).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "io/json.h"
#include "study/case_study.h"

namespace study {

// The built-in study `name`; an io::ConfigError listing the known ones otherwise.
CaseStudy find_case_study(const std::string& name);

// The cases of `s` in `group` (empty: all) with one of `labels` (empty: all), each configuration
// checked with the `common` overrides (--set) before any run: an io::ConfigError names the bad
// key, or the case whose parameters are out of range.
std::vector<StudyCase> select_cases(const CaseStudy& s, const std::string& group,
                                    const std::vector<std::string>& labels,
                                    const std::vector<std::string>& common);

struct CaseRow {
  StudyCase study_case;
  std::vector<double> values_MPa;  // the replicates that finished
  double mean_MPa = 0, std_MPa = 0;
  double relative = 0;                      // mean / its group's reference mean - 1
  double steps = 0, wall_s = 0, cpu_s = 0;  // per run, means
  int failed = 0;
  std::string message;                          // why the last failed replicate failed
  std::map<std::string, double> section_means;  // mean strength under each rule [MPa]
};

// sigma(D) = sigma_inf (1 + c D), fitted by least squares in sigma, and sigma = k D^p, fitted in
// log-log, over one scene's sizes under one section rule (D in mm).
struct SizeLaw {
  std::string group, rule;
  std::size_t sizes = 0;
  double coarsest_MPa = 0, finest_MPa = 0;
  double sigma_inf_MPa = 0, c_per_mm = 0, r2 = 0;
  double max_relative_residual = 0;  // of the linear law
  double p = 0, r2_power = 0;
};

struct CaseReport {
  std::string name, description;
  int replicates = 0;
  std::vector<CaseRow> rows;  // one per case, in order
  bool size_law = false;
  std::vector<SizeLaw> size_laws;
};

CaseReport case_report(const CaseStudy& s, const std::vector<StudyCase>& cases,
                       const std::vector<CaseResult>& results, int replicates);

// Keys: study, description, replicates, cases [{group, label, scene, reference, mean_MPa,
// std_MPa, relative_to_reference, steps, wall_s, cpu_s, failed, message, values_MPa, sections}],
// size_laws [{group, section, sizes, coarsest_MPa, finest_MPa, sigma_inf_MPa, c_per_mm, r2,
// max_relative_residual, p, r2_power}] (the particle-size study).
io::Json case_report_json(const CaseReport& r);

}  // namespace study
