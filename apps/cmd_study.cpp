// `icedem study NAME [--jobs N] [--replicates N] [--csv FILE]`: the built-in convergence and
// sensitivity studies of the two scenes, study/studies/NAME.toml, run by study::run_cases (each
// case the scene's defaults plus overrides, at several perturbed time-step fractions); the
// table gives the mean, the scatter, the change against a reference case, the steps and the wall
// time per run. Every run's peak load is also read through each section rule (the peak force does
// not depend on it; --sections-csv FILE), and the particle-size study fits a size law sigma(D)
// to each scene and rule.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>

#include "apps/commands.h"
#include "apps/common.h"
#include "apps/study_resolution.h"
#include "study/case_report.h"
#include "study/case_study.h"

namespace app {

namespace {

using study::CaseReport;
using study::CaseResult;
using study::CaseRow;
using study::StudyCase;

// The size laws (study::SizeLaw): the change from the coarsest to the finest size says how far
// the rule's strength is from settled.
void print_size_laws(const CaseReport& r) {
  std::printf(
      "\nSize laws: sigma(D) = sigma_inf (1 + c D) and sigma = k D^p, D in mm (r2 and the largest\n"
      "relative residual give the fit quality; with 2 sizes every fit is exact):\n\n");
  std::printf(
      "| scene | section | sizes | coarsest -> finest (MPa) | change | sigma_inf (MPa) | c (1/mm) "
      "| r2 | max resid | p | r2 (power) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const study::SizeLaw& l : r.size_laws)
    std::printf(
        "| %s | %s | %zu | %.4f -> %.4f | %+.1f %% | %.4f | %.4g | %.4f | %.2f %% | %.4f | %.4f "
        "|\n",
        l.group.c_str(), l.rule.c_str(), l.sizes, l.coarsest_MPa, l.finest_MPa,
        100 * (l.finest_MPa / l.coarsest_MPa - 1), l.sigma_inf_MPa, l.c_per_mm, l.r2,
        100 * l.max_relative_residual, l.p, l.r2_power);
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
  bool json = false;                    // the tables as one JSON object (study::case_report_json)
  ResolutionArgs resolution;            // study resolution: calibrations, not forward cases
};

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
      },
      nullptr,
      [&](const StudyCase& sc, std::uint64_t seed) {
        return stderr_packing_progress("study " + a.name + ": " + sc.group + " / " + sc.label +
                                       " seed " + std::to_string(seed));
      });
  if (!a.sections_csv.empty()) {
    std::ofstream out(a.sections_csv);
    out << runs.sections_csv;
    if (!out) throw Exit(kExitFailure, "study: cannot write " + a.sections_csv);
  }
  return std::move(runs.results);
}

// The case table as CSV (--csv).
std::string csv_text(const CaseReport& r) {
  std::ostringstream csv;
  csv << "group,case,scene,mean_MPa,std_MPa,relative_to_reference,steps,wall_s,cpu_s,failed,values_"
         "MPa\n";
  for (const CaseRow& row : r.rows) {
    const StudyCase& sc = row.study_case;
    csv << sc.group << "," << sc.label << "," << sc.scene << "," << row.mean_MPa << ","
        << row.std_MPa << "," << row.relative << "," << row.steps << "," << row.wall_s << ","
        << row.cpu_s << "," << row.failed << ",";
    for (size_t v = 0; v < row.values_MPa.size(); ++v) csv << (v ? ";" : "") << row.values_MPa[v];
    csv << "\n";
  }
  return csv.str();
}

// The markdown tables on stdout.
void print_tables(const CaseReport& r) {
  std::printf("%s\n\n", r.description.c_str());
  std::printf(
      "| group | case | mean (MPa) | std (MPa) | vs reference | steps | wall per run (s) | CPU per "
      "run (s) | failed |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (const CaseRow& row : r.rows) {
    const StudyCase& sc = row.study_case;
    if (row.values_MPa.empty())  // every replicate failed: say why, print no number
      std::printf("| %s | %s | - | - | - | - | - | - | %d: %s |\n", sc.group.c_str(),
                  sc.label.c_str(), row.failed, row.message.c_str());
    else
      std::printf("| %s | %s%s | %.4f | %.4f | %+.2f %% | %.0f | %.2f | %.3f | %d |\n",
                  sc.group.c_str(), sc.label.c_str(), sc.reference ? " (ref)" : "", row.mean_MPa,
                  row.std_MPa, 100 * row.relative, row.steps, row.wall_s, row.cpu_s, row.failed);
  }
  bool any_sections = false;
  for (const CaseRow& row : r.rows) any_sections = any_sections || !row.section_means.empty();
  if (any_sections) {
    std::printf(
        "\nThe same peak loads through each section rule (the table above uses the configured "
        "one):\n\n");
    std::printf(
        "| group | case | nominal (MPa) | envelope (MPa) | tributary (MPa) "
        "|\n|---|---|---|---|---|\n");
    for (const CaseRow& row : r.rows) {
      if (row.section_means.empty()) continue;
      std::printf("| %s | %s | %.4f | %.4f | %.4f |\n", row.study_case.group.c_str(),
                  row.study_case.label.c_str(), row.section_means.at("nominal"),
                  row.section_means.at("envelope"), row.section_means.at("tributary"));
    }
  }
  if (r.size_law) print_size_laws(r);
  std::printf(
      "\n%d replicates per case (time-step fraction x 0.625 ... 1); command: icedem study %s\n",
      r.replicates, r.name.c_str());
}

// The tables on stdout (or the JSON object with --json), the CSV to a.csv.
void print_results(const StudyArgs& a, const CaseReport& r) {
  if (a.json)
    std::printf("%s\n", study::case_report_json(r).str().c_str());
  else
    print_tables(r);
  if (!a.csv.empty()) {
    std::ofstream out(a.csv);
    out << csv_text(r);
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
    r.json = a.json;
    resolution_study(r);
    return;
  }
  const study::CaseStudy chosen = study::find_case_study(a.name);
  // The study's own replicate count unless --replicates, and --section as overrides of both
  // scenes after every --set.
  StudyArgs plan = a;
  if (plan.replicates <= 0) plan.replicates = chosen.replicates;
  if (!plan.section.empty())
    for (const std::string& o : io::section_overrides(plan.section)) plan.set.push_back(o);
  const std::vector<StudyCase> cases =
      study::select_cases(chosen, plan.only_group, plan.only_cases, plan.set);
  print_results(plan, study::case_report(chosen, cases, run_cases(plan, cases), plan.replicates));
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
  cmd->add_flag("--json", a->json,
                "Print the tables as one JSON object on stdout (keys of study/case_report.h; "
                "resolution: study/resolution.h)");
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
  cmd->add_flag(
      "--cold-starts", r.cold_starts,
      "resolution: start every size by the calibration's own start rule (default: every size "
      "after the first starts at the previous size's fit)");
  cmd->callback([a] { study_command(*a); });
}

}  // namespace app
