// `icedem study NAME [--jobs N] [--replicates N] [--csv FILE]`: the built-in convergence and
// sensitivity studies of the two scenes, study/studies/NAME.toml, run by study::run_cases (each
// case the scene's defaults plus overrides, at several perturbed time-step fractions); the
// table gives the mean, the scatter, the change against a reference case, the steps and the wall
// time per run. Every run's peak load is also read through each section rule (the peak force does
// not depend on it; --sections-csv FILE), and the particle-size study fits a size law sigma(D)
// to each scene and rule.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <variant>

#include "apps/commands.h"
#include "apps/common.h"
#include "apps/study_resolution.h"
#include "calibrate/dem/ensemble.h"
#include "dem/scenes/scene.h"
#include "parallel/thread_pool.h"
#include "study/analysis.h"
#include "study/case_study.h"

namespace app {

namespace {

using study::CaseResult;
using study::CaseStudy;
using study::StudyCase;

double mean(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x / v.size();
  return v.empty() ? NAN : m;
}
// The sample standard deviation (cal::ensemble_stats); 0 for fewer than two values.
double stdev(const std::vector<double>& v) {
  return v.size() < 2 ? 0 : cal::ensemble_stats(v).sd;
}

// The least-squares line (study::fit_line) and its largest |residual| / y.
double max_relative_residual(const study::LinearFit& f, const std::vector<double>& x,
                             const std::vector<double>& y) {
  double m = 0;
  for (size_t i = 0; i < x.size(); ++i)
    m = std::max(m, std::abs((y[i] - (f.intercept + f.slope * x[i])) / y[i]));
  return m;
}

// Per group (one scene) and section rule: sigma(D) = sigma_inf (1 + c D), fitted by least
// squares in sigma, and sigma = k D^p, fitted in log-log; the change from the coarsest to the
// finest size says how far the rule's strength is from settled.
void print_size_laws(const std::vector<StudyCase>& cases, const std::vector<CaseResult>& results) {
  std::printf(
      "\nSize laws: sigma(D) = sigma_inf (1 + c D) and sigma = k D^p, D in mm (r2 and the largest\n"
      "relative residual give the fit quality; with 2 sizes every fit is exact):\n\n");
  std::printf(
      "| scene | section | sizes | coarsest -> finest (MPa) | change | sigma_inf (MPa) | c (1/mm) "
      "| r2 | max resid | p | r2 (power) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<std::string> groups;
  for (const StudyCase& sc : cases)
    if (std::find(groups.begin(), groups.end(), sc.group) == groups.end())
      groups.push_back(sc.group);
  for (const std::string& g : groups)
    for (const std::string& rule : io::section_rule_names()) {
      std::vector<std::pair<double, double>> pts;  // (D, mean sigma), coarsest first
      for (size_t k = 0; k < cases.size(); ++k)
        if (cases[k].group == g && results[k].sections.count(rule))
          pts.push_back({results[k].diameter_mm, mean(results[k].sections.at(rule))});
      std::sort(pts.begin(), pts.end(),
                [](const auto& p, const auto& q) { return p.first > q.first; });
      if (pts.empty()) continue;
      std::vector<double> d, s, ld, ls;
      for (const auto& [dm, sg] : pts) {
        d.push_back(dm);
        s.push_back(sg);
        ld.push_back(std::log(dm));
        ls.push_back(std::log(sg));
      }
      const study::LinearFit lin = study::fit_line(d, s), pw = study::fit_line(ld, ls);
      std::printf(
          "| %s | %s | %zu | %.4f -> %.4f | %+.1f %% | %.4f | %.4g | %.4f | %.2f %% | %.4f | %.4f "
          "|\n",
          g.c_str(), rule.c_str(), pts.size(), s.front(), s.back(),
          100 * (s.back() / s.front() - 1), lin.intercept, lin.slope / lin.intercept, lin.r2,
          100 * max_relative_residual(lin, d, s), pw.slope, pw.r2);
    }
}

struct StudyArgs {
  std::string name;
  int jobs = 0;
  int replicates = 0;  // 0: the study's own number
  std::string csv, sections_csv;
  std::string only_group;
  std::vector<std::string> only_cases;  // labels; empty = all
  std::string section;                  // --section: both scenes' rule for the main table
  std::vector<std::string> set;         // overrides for every case
  ResolutionArgs resolution;            // study resolution: calibrations, not forward cases
};

// The cases of `study` that a selects, every configuration checked.
std::vector<StudyCase> select_cases(const StudyArgs& a, const CaseStudy& study) {
  std::vector<StudyCase> cases;
  auto wanted = [&](const StudyCase& sc) {
    return (a.only_group.empty() || sc.group == a.only_group) &&
           (a.only_cases.empty() ||
            std::find(a.only_cases.begin(), a.only_cases.end(), sc.label) != a.only_cases.end());
  };
  for (const StudyCase& sc : study.cases)
    if (wanted(sc)) cases.push_back(sc);
  if (cases.empty()) throw Exit(kExitBadInput, "study: no case matches --group / --case");

  // Every case's configuration is checked here, in the main thread: a bad --set is exit 2
  // with the key named, not an exception in a worker.
  for (const StudyCase& sc : cases) {
    try {
      const io::RunConfig cfg = study::case_config(sc, 0, 1, a.set);
      std::visit([](const auto& scene) { scene.validate(); }, cfg.scene);
      cfg.material.validate();
      cfg.run.validate();
    } catch (const io::ConfigError& e) {
      throw Exit(kExitBadInput, std::string("study: ") + e.what());
    } catch (const dem::ParameterError& e) {
      throw Exit(kExitBadInput, "study case " + sc.label + ": " + e.what());
    }
  }
  return cases;
}

// Every case's replicates on a.jobs threads (study::run_cases), a progress line per run.
std::vector<CaseResult> run_cases(const StudyArgs& a, const std::vector<StudyCase>& cases) {
  const int workers =
      std::max(1, a.jobs > 0 ? a.jobs : static_cast<int>(std::thread::hardware_concurrency()));
  std::fprintf(stderr, "study %s: %zu runs on %d threads\n", a.name.c_str(),
               cases.size() * static_cast<size_t>(a.replicates), workers);
  study::CaseRuns runs = study::run_cases(
      cases, a.replicates, a.set, workers,
      [&](size_t done, size_t total, const StudyCase& sc, const dem::Result& r) {
        std::fprintf(stderr, "study %s: %zu/%zu  %s / %s  %.4g MPa  %s\n", a.name.c_str(), done,
                     total, sc.group.c_str(), sc.label.c_str(), r.peak_stress / 1e6,
                     dem::to_string(r.status));
      });
  if (!a.sections_csv.empty()) {
    std::ofstream out(a.sections_csv);
    out << runs.sections_csv;
    if (!out) throw Exit(kExitFailure, "study: cannot write " + a.sections_csv);
  }
  return std::move(runs.results);
}

// The tables on stdout, the CSV to a.csv.
void print_results(const StudyArgs& a, const CaseStudy& study, const std::vector<StudyCase>& cases,
                   const std::vector<CaseResult>& results) {
  // Reference of each group: its reference case (or its first case).
  std::map<std::string, double> reference;
  for (size_t k = 0; k < cases.size(); ++k)
    if (!reference.count(cases[k].group)) reference[cases[k].group] = mean(results[k].values_MPa);
  for (size_t k = 0; k < cases.size(); ++k)
    if (cases[k].reference) reference[cases[k].group] = mean(results[k].values_MPa);
  std::printf("%s\n\n", study.description.c_str());
  std::printf(
      "| group | case | mean (MPa) | std (MPa) | vs reference | steps | wall per run (s) | CPU per "
      "run (s) | failed |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  std::ostringstream csv;
  csv << "group,case,scene,mean_MPa,std_MPa,relative_to_reference,steps,wall_s,cpu_s,failed,values_"
         "MPa\n";
  for (size_t k = 0; k < cases.size(); ++k) {
    const CaseResult& cr = results[k];
    const double m = mean(cr.values_MPa);
    const double ref = reference[cases[k].group];
    std::vector<double> steps(cr.steps.begin(), cr.steps.end());
    if (cr.values_MPa.empty()) {  // every replicate failed: say why, print no number
      std::printf("| %s | %s | - | - | - | - | - | - | %d: %s |\n", cases[k].group.c_str(),
                  cases[k].label.c_str(), cr.failed, cr.message.c_str());
    } else {
      std::printf("| %s | %s%s | %.4f | %.4f | %+.2f %% | %.0f | %.2f | %.3f | %d |\n",
                  cases[k].group.c_str(), cases[k].label.c_str(),
                  cases[k].reference ? " (ref)" : "", m, stdev(cr.values_MPa), 100 * (m / ref - 1),
                  mean(steps), mean(cr.wall_s), mean(cr.cpu_s), cr.failed);
    }
    csv << cases[k].group << "," << cases[k].label << "," << cases[k].scene << "," << m << ","
        << stdev(cr.values_MPa) << "," << m / ref - 1 << "," << mean(steps) << ","
        << mean(cr.wall_s) << "," << mean(cr.cpu_s) << "," << cr.failed << ",";
    for (size_t v = 0; v < cr.values_MPa.size(); ++v) csv << (v ? ";" : "") << cr.values_MPa[v];
    csv << "\n";
  }
  bool any_sections = false;
  for (const CaseResult& cr : results) any_sections = any_sections || !cr.sections.empty();
  if (any_sections) {
    std::printf(
        "\nThe same peak loads through each section rule (the table above uses the configured "
        "one):\n\n");
    std::printf(
        "| group | case | nominal (MPa) | envelope (MPa) | tributary (MPa) "
        "|\n|---|---|---|---|---|\n");
    for (size_t k = 0; k < cases.size(); ++k) {
      const CaseResult& cr = results[k];
      if (cr.sections.empty()) continue;
      std::printf("| %s | %s | %.4f | %.4f | %.4f |\n", cases[k].group.c_str(),
                  cases[k].label.c_str(), mean(cr.sections.at("nominal")),
                  mean(cr.sections.at("envelope")), mean(cr.sections.at("tributary")));
    }
  }
  if (study.size_law) print_size_laws(cases, results);
  std::printf(
      "\n%d replicates per case (time-step fraction x 0.625 ... 1); command: icedem study %s\n",
      a.replicates, a.name.c_str());
  if (!a.csv.empty()) {
    std::ofstream out(a.csv);
    out << csv.str();
    if (!out) throw Exit(kExitFailure, "study: cannot write " + a.csv);
  }
}

// The resolution study runs calibrations, not cases: the case-study flags have nothing to act
// on, and ignoring them silently would leave a user believing they did.
void refuse_case_flags(const StudyArgs& a) {
  const auto refuse = [](bool given, const std::string& flag) {
    if (given)
      throw Exit(kExitBadInput, "study resolution: " + flag +
                                    " applies to the case studies only (each calibration runs "
                                    "its forward runs two at a time); drop it");
  };
  refuse(a.jobs != 0, "--jobs");
  refuse(a.replicates > 0, "--replicates");
  refuse(!a.only_group.empty(), "--group");
  refuse(!a.only_cases.empty(), "--case");
  refuse(!a.sections_csv.empty(), "--sections-csv");
}

void study_command(const StudyArgs& a) {
  if (a.name == "resolution") {
    ResolutionArgs r = a.resolution;
    r.set.insert(r.set.end(), a.set.begin(), a.set.end());
    if (!a.section.empty())
      for (const std::string& o : io::section_overrides(a.section)) r.set.push_back(o);
    refuse_case_flags(a);
    r.csv = a.csv;
    resolution_study(r);
    return;
  }
  const std::vector<std::string> names = study::case_study_names();
  if (std::find(names.begin(), names.end(), a.name) == names.end()) {
    std::string known;
    for (const std::string& n : names) known += " " + n;
    throw Exit(kExitBadInput,
               "study: unknown study '" + a.name + "' (known:" + known + " resolution)");
  }
  const CaseStudy chosen = study::builtin_case_study(a.name);
  // The study's own replicate count unless --replicates, and --section as overrides of both
  // scenes after every --set.
  StudyArgs plan = a;
  if (plan.replicates <= 0) plan.replicates = chosen.replicates;
  if (!plan.section.empty())
    for (const std::string& o : io::section_overrides(plan.section)) plan.set.push_back(o);
  const std::vector<StudyCase> cases = select_cases(plan, chosen);
  print_results(plan, chosen, cases, run_cases(plan, cases));
}

}  // namespace

void add_study_command(CLI::App& app) {
  auto a = std::make_shared<StudyArgs>();
  CLI::App* cmd = app.add_subcommand("study",
                                     "Built-in convergence and sensitivity studies (quasi-static, "
                                     "bending-geometry, sensitivity, accuracy, "
                                     "particle-size) and the resolution study (calibrations)");
  cmd->add_option("name", a->name, "Study name")->required();
  cmd->add_option("--jobs", a->jobs, "Worker threads (default: all cores)")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--replicates", a->replicates,
                  "Perturbed runs per case (default 4; particle-size: 1)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--group", a->only_group, "Run only the cases of this group");
  cmd->add_option("--case", a->only_cases,
                  "Run only the cases with this label, e.g. \"D 20 mm\" (repeatable)");
  cmd->add_option("--csv", a->csv, "Also write the table as CSV");
  cmd->add_option(
      "--sections-csv", a->sections_csv,
      "Also write every run's strength under each section rule as CSV (one row per run and rule)");
  add_section_option(cmd, a->section);
  cmd->add_option("--set", a->set,
                  "KEY=VALUE applied to every case before its own overrides (repeatable)");
  ResolutionArgs& r = a->resolution;
  cmd->add_option("--spheres-across", r.spheres_across,
                  "resolution: the sizes h / D to calibrate at (default 10,15,20)")
      ->delimiter(',')
      ->check(CLI::Range(2.0, 200.0));
  cmd->add_option("--calibration", r.calibration,
                  "resolution: calibration file (targets, constraint, method, scenes)");
  cmd->add_option("--target", r.target, "resolution: bohai-mean or bohai-max")
      ->check(CLI::IsMember({"bohai-mean", "bohai-max"}));
  cmd->add_option("--sigma-c", r.sigma_c, "resolution: target sigma_c [MPa]")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--sigma-f", r.sigma_f, "resolution: target sigma_f [MPa]")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--compression", r.compression, "resolution: base compression run file");
  cmd->add_option("--bending", r.bending, "resolution: base bending run file");
  cmd->add_option("--max-evaluations", r.max_evaluations, "resolution: budget of pairs per size")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--realizations", r.realizations,
                  "resolution: samples per calibration point (random packings; default: the "
                  "calibration file's)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--journals", r.journals,
                  "resolution: keep each size's calibration journal in PREFIX_hD<N>.h5 (resumed "
                  "when it exists, so a killed study goes on where it stopped)");
  cmd->add_flag("--quiet", r.quiet, "resolution: no calibration progress on stderr");
  cmd->callback([a] { study_command(*a); });
}

}  // namespace app
