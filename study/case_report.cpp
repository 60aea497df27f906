#include "study/case_report.h"

#include <algorithm>
#include <cmath>
#include <variant>

#include "calibrate/dem/ensemble.h"
#include "study/analysis.h"

namespace study {

namespace {

double mean(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x / v.size();
  return v.empty() ? NAN : m;
}
// The sample standard deviation (cal::ensemble_stats); 0 for fewer than two values.
double stdev(const std::vector<double>& v) {
  return v.size() < 2 ? 0 : cal::ensemble_stats(v).sd;
}

// The largest |residual| / y of the line f through (x, y).
double max_relative_residual(const LinearFit& f, const std::vector<double>& x,
                             const std::vector<double>& y) {
  double m = 0;
  for (size_t i = 0; i < x.size(); ++i)
    m = std::max(m, std::abs((y[i] - (f.intercept + f.slope * x[i])) / y[i]));
  return m;
}

CaseRow case_row(const StudyCase& sc, const CaseResult& cr, double reference) {
  CaseRow row;
  row.study_case = sc;
  row.values_MPa = cr.values_MPa;
  row.mean_MPa = mean(cr.values_MPa);
  row.std_MPa = stdev(cr.values_MPa);
  row.relative = row.mean_MPa / reference - 1;
  row.steps = mean(std::vector<double>(cr.steps.begin(), cr.steps.end()));
  row.wall_s = mean(cr.wall_s);
  row.cpu_s = mean(cr.cpu_s);
  row.failed = cr.failed;
  row.message = cr.message;
  for (const auto& [rule, values] : cr.sections) row.section_means[rule] = mean(values);
  return row;
}

// The size law of one group (a scene) under one rule; nothing when no case has the rule.
std::vector<SizeLaw> size_law(const std::string& group, const std::string& rule,
                              const std::vector<StudyCase>& cases,
                              const std::vector<CaseResult>& results) {
  std::vector<std::pair<double, double>> pts;  // (D, mean sigma), coarsest first
  for (size_t k = 0; k < cases.size(); ++k)
    if (cases[k].group == group && results[k].sections.count(rule))
      pts.push_back({results[k].diameter_mm, mean(results[k].sections.at(rule))});
  std::sort(pts.begin(), pts.end(), [](const auto& p, const auto& q) { return p.first > q.first; });
  if (pts.empty()) return {};
  std::vector<double> d, s, ld, ls;
  for (const auto& [dm, sg] : pts) {
    d.push_back(dm);
    s.push_back(sg);
    ld.push_back(std::log(dm));
    ls.push_back(std::log(sg));
  }
  const LinearFit lin = fit_line(d, s), pw = fit_line(ld, ls);
  SizeLaw law{group, rule, pts.size(), s.front(), s.back()};
  law.sigma_inf_MPa = lin.intercept;
  law.c_per_mm = lin.slope / lin.intercept;
  law.r2 = lin.r2;
  law.max_relative_residual = max_relative_residual(lin, d, s);
  law.p = pw.slope;
  law.r2_power = pw.r2;
  return {law};
}

std::vector<SizeLaw> size_laws(const std::vector<StudyCase>& cases,
                               const std::vector<CaseResult>& results) {
  std::vector<std::string> groups;
  for (const StudyCase& sc : cases)
    if (std::find(groups.begin(), groups.end(), sc.group) == groups.end())
      groups.push_back(sc.group);
  std::vector<SizeLaw> laws;
  for (const std::string& g : groups)
    for (const std::string& rule : io::section_rule_names())
      for (SizeLaw& law : size_law(g, rule, cases, results)) laws.push_back(std::move(law));
  return laws;
}

}  // namespace

CaseStudy find_case_study(const std::string& name) {
  const std::vector<std::string> names = case_study_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string known;
    for (const std::string& n : names) known += " " + n;
    throw io::ConfigError("", "",
                          "study: unknown study '" + name + "' (known:" + known + " resolution)");
  }
  return builtin_case_study(name);
}

std::vector<StudyCase> select_cases(const CaseStudy& s, const std::string& group,
                                    const std::vector<std::string>& labels,
                                    const std::vector<std::string>& common) {
  std::vector<StudyCase> cases;
  for (const StudyCase& sc : s.cases)
    if ((group.empty() || sc.group == group) &&
        (labels.empty() || std::find(labels.begin(), labels.end(), sc.label) != labels.end()))
      cases.push_back(sc);
  if (cases.empty()) throw io::ConfigError("", "", "study: no case matches --group / --case");
  // Every case's configuration is checked here, before any run: a bad --set names its key, not
  // an exception in a worker.
  for (const StudyCase& sc : cases) {
    try {
      const io::RunConfig cfg = case_config(sc, 0, 1, common);
      std::visit([](const auto& scene) { scene.validate(); }, cfg.scene);
      cfg.material.validate();
      cfg.run.validate();
    } catch (const io::ConfigError& e) {
      throw io::ConfigError("", "", std::string("study: ") + e.what());
    } catch (const dem::ParameterError& e) {
      throw io::ConfigError("", "", "study case " + sc.label + ": " + e.what());
    }
  }
  return cases;
}

CaseReport case_report(const CaseStudy& s, const std::vector<StudyCase>& cases,
                       const std::vector<CaseResult>& results, int replicates) {
  // Reference of each group: its reference case (or its first case).
  std::map<std::string, double> reference;
  for (size_t k = 0; k < cases.size(); ++k)
    if (!reference.count(cases[k].group)) reference[cases[k].group] = mean(results[k].values_MPa);
  for (size_t k = 0; k < cases.size(); ++k)
    if (cases[k].reference) reference[cases[k].group] = mean(results[k].values_MPa);
  CaseReport r;
  r.name = s.name;
  r.description = s.description;
  r.replicates = replicates;
  for (size_t k = 0; k < cases.size(); ++k)
    r.rows.push_back(case_row(cases[k], results[k], reference[cases[k].group]));
  r.size_law = s.size_law;
  if (s.size_law) r.size_laws = size_laws(cases, results);
  return r;
}

io::Json case_report_json(const CaseReport& r) {
  std::vector<io::Json> rows;
  for (const CaseRow& row : r.rows) {
    io::Json sections;
    for (const auto& [rule, m] : row.section_means) sections.add(rule, m);
    io::Json j;
    j.add("group", row.study_case.group)
        .add("label", row.study_case.label)
        .add("scene", row.study_case.scene)
        .add("reference", row.study_case.reference)
        .add("mean_MPa", row.mean_MPa)
        .add("std_MPa", row.std_MPa)
        .add("relative_to_reference", row.relative)
        .add("steps", row.steps)
        .add("wall_s", row.wall_s)
        .add("cpu_s", row.cpu_s)
        .add("failed", row.failed)
        .add("message", row.message)
        .add("values_MPa", row.values_MPa)
        .add("sections", sections);
    rows.push_back(j);
  }
  std::vector<io::Json> laws;
  for (const SizeLaw& law : r.size_laws) {
    io::Json j;
    j.add("group", law.group)
        .add("section", law.rule)
        .add("sizes", static_cast<long long>(law.sizes))
        .add("coarsest_MPa", law.coarsest_MPa)
        .add("finest_MPa", law.finest_MPa)
        .add("sigma_inf_MPa", law.sigma_inf_MPa)
        .add("c_per_mm", law.c_per_mm)
        .add("r2", law.r2)
        .add("max_relative_residual", law.max_relative_residual)
        .add("p", law.p)
        .add("r2_power", law.r2_power);
    laws.push_back(j);
  }
  io::Json j;
  j.add("study", r.name)
      .add("description", r.description)
      .add("replicates", r.replicates)
      .add("cases", rows)
      .add("size_laws", laws);
  return j;
}

}  // namespace study
