// `icedem study NAME [--jobs N] [--replicates N] [--csv FILE]`: built-in convergence and
// sensitivity studies of the two scenes. Each case is the scene's defaults plus overrides, run
// at several perturbed time-step fractions (docs/model.md 5.4: a perfect lattice fails by a
// cascade, so single runs scatter by a percent or two); the table gives the mean, the scatter, the
// change against a reference case, the steps and the wall time per run.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <variant>
#include <ctime>

#include "apps/commands.h"
#include "apps/common.h"
#include "dem/scenes/scene.h"
#include "parallel/thread_pool.h"

namespace app {

namespace {

struct StudyCase {
  std::string group;  // cases in a group are compared with the group's reference
  std::string label;
  std::string scene;  // "compression" | "bending"
  std::vector<std::string> overrides;
  bool reference = false;
};

struct Study {
  std::string description;
  std::vector<StudyCase> cases;
};

StudyCase c(std::string group, std::string label, std::string scene, std::vector<std::string> o,
            bool ref = false) {
  return {std::move(group), std::move(label), std::move(scene), std::move(o), ref};
}

std::map<std::string, Study> studies() {
  std::map<std::string, Study> s;
  {
    Study q{"Quasi-static convergence: halve the loading speed until the mean moves < 1 %.", {}};
    for (double v : {0.05, 0.025, 0.0125, 0.00625})
      q.cases.push_back(c("compression speed", std::to_string(v) + " m/s", "compression",
                          {"compression.loading_speed_m_s=" + std::to_string(v),
                           "compression.approach_speed_m_s=" + std::to_string(std::max(v, 0.05))},
                          v == 0.00625));
    for (double v : {0.025, 0.0125, 0.00625, 0.003125})
      q.cases.push_back(c("bending speed", std::to_string(v) + " m/s", "bending",
                          {"bending.loading_speed_m_s=" + std::to_string(v),
                           "bending.approach_speed_m_s=" + std::to_string(std::max(v, 0.05))},
                          v == 0.003125));
    q.cases.push_back(c("approach compression", "constant 0.0125", "compression",
                        {"compression.approach_speed_m_s=0.0125"}, true));
    q.cases.push_back(c("approach compression", "approach 0.05", "compression", {}));
    q.cases.push_back(c("approach bending", "constant 0.00625", "bending",
                        {"bending.approach_speed_m_s=0.00625"}, true));
    q.cases.push_back(c("approach bending", "approach 0.05", "bending", {}));
    s["quasi-static"] = q;
  }
  {
    Study g{"Three-point bending geometry (docs/model.md 5.2): stacking, span, tool radius, "
            "particle size.",
            {}};
    for (std::string st : {"width", "height"})
      g.cases.push_back(c("stacking", st, "bending", {"bending.stacking=" + st}, st == "width"));
    for (double span : {300.0, 400.0, 460.0})
      g.cases.push_back(c("span", std::to_string(static_cast<int>(span)) + " mm", "bending",
                          {"bending.span_mm=" + std::to_string(span)}, span == 400.0));
    for (double r : {5.0, 10.0, 20.0})
      g.cases.push_back(c("tool radius", std::to_string(static_cast<int>(r)) + " mm", "bending",
                          {"bending.nose_radius_mm=" + std::to_string(r),
                           "bending.support_radius_mm=" + std::to_string(r)},
                          r == 10.0));
    for (double d : {16.0, 12.0, 8.0})
      g.cases.push_back(c("particle size", "D " + std::to_string(static_cast<int>(d)) + " mm", "bending",
                          {"bending.diameter_mm=" + std::to_string(d)}, d == 8.0));
    s["bending-geometry"] = g;
  }
  {
    Study t{"Sensitivity to damping, time step and bond radius rule (both scenes).", {}};
    for (std::string scene : {"compression", "bending"}) {
      t.cases.push_back(c("damping " + scene, "local 0.7", scene, {}, true));
      t.cases.push_back(c("damping " + scene, "local 0.3", scene, {"run.local_damping=0.3"}));
      t.cases.push_back(c("damping " + scene, "viscous 0.05", scene, {"run.damping=viscous"}));
      t.cases.push_back(c("damping " + scene, "viscous 0.2", scene,
                          {"run.damping=viscous", "run.viscous_damping=0.2"}));
      for (double f : {0.1, 0.2, 0.4, 0.8})
        t.cases.push_back(c("dt " + scene, "dt_fraction " + std::to_string(f), scene,
                            {"run.dt_fraction=" + std::to_string(f)}, f == 0.1));
      t.cases.push_back(c("bond radius " + scene, "min", scene, {}, true));
      t.cases.push_back(c("bond radius " + scene, "mean", scene, {"material.bond_radius=mean"}));
    }
    s["sensitivity"] = t;
  }
  {
    Study a{"Speed against error: each knob against a converged reference (slow, small step).", {}};
    for (std::string scene : {"compression", "bending"}) {
      const std::string sec = scene == "compression" ? "compression." : "bending.";
      const std::string slow = scene == "compression" ? "0.003125" : "0.0015625";
      const std::vector<std::string> ref = {sec + "loading_speed_m_s=" + slow,
                                            sec + "approach_speed_m_s=" + slow, "run.dt_fraction=0.4"};
      a.cases.push_back(c(scene, "reference (slow, dt 0.4)", scene, ref, true));
      a.cases.push_back(c(scene, "defaults", scene, {}));
      a.cases.push_back(c(scene, "2x loading speed", scene,
                          {sec + "loading_speed_m_s=" + std::string(scene == "compression" ? "0.025" : "0.0125")}));
      a.cases.push_back(c(scene, "no fast approach", scene,
                          {sec + "approach_speed_m_s=" + std::string(scene == "compression" ? "0.0125" : "0.00625")}));
      a.cases.push_back(c(scene, "dt_fraction 0.4", scene, {"run.dt_fraction=0.4"}));
      a.cases.push_back(c(scene, "stop_fraction 0.8", scene, {"run.stop_fraction=0.8"}));
      a.cases.push_back(c(scene, "local damping 0.9", scene, {"run.local_damping=0.9"}));
      a.cases.push_back(c(scene, "density x4 (mass scaling)", scene, {"material.density_kg_m3=3680"}));
      // Further knobs: each one default moved towards cheaper or dearer.
      const bool comp = scene == "compression";
      a.cases.push_back(c(scene, "0.5x loading speed", scene,
                          {sec + "loading_speed_m_s=" + std::string(comp ? "0.00625" : "0.003125")}));
      a.cases.push_back(c(scene, "4x loading speed", scene,
                          {sec + "loading_speed_m_s=" + std::string(comp ? "0.05" : "0.025")}));
      a.cases.push_back(c(scene, "approach 0.1 m/s", scene, {sec + "approach_speed_m_s=0.1"}));
      a.cases.push_back(c(scene, "approach 0.2 m/s", scene, {sec + "approach_speed_m_s=0.2"}));
      a.cases.push_back(c(scene, "dt_fraction 0.9", scene, {"run.dt_fraction=0.9"}));
      a.cases.push_back(c(scene, "dt_fraction 0.95", scene, {"run.dt_fraction=0.95"}));
      a.cases.push_back(c(scene, "stop_fraction 0.9", scene, {"run.stop_fraction=0.9"}));
      a.cases.push_back(c(scene, "local damping 0.5", scene, {"run.local_damping=0.5"}));
      a.cases.push_back(c(scene, "density x16 (mass scaling)", scene, {"material.density_kg_m3=14720"}));
      // Particle size changes the model, not only its numerics: listed for the cost it saves.
      a.cases.push_back(c(scene, comp ? "D 25 mm (coarser)" : "D 20 mm (coarser)", scene,
                          {sec + "diameter_mm=" + std::string(comp ? "25" : "20")}));
    }
    s["accuracy"] = a;
  }
  return s;
}

struct CaseResult {
  std::vector<double> values_MPa;
  std::vector<long long> steps;
  std::vector<double> wall_s;
  std::vector<double> cpu_s;  // thread CPU time per run: robust on a shared, loaded machine
  int failed = 0;
  std::string message;
  std::map<std::string, std::vector<double>> sections;  // bending: sigma_f with other Eq. 11 sections
};

double mean(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x / v.size();
  return v.empty() ? NAN : m;
}
double stdev(const std::vector<double>& v) {
  if (v.size() < 2) return 0;
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / (v.size() - 1));
}

// `common` (--set) applies to every case first, so that a case's own overrides win: a whole
// study can be run on a coarser sample (the functional test runs one on a tiny block).
io::RunConfig case_config(const StudyCase& sc, int replicate, int replicates,
                          const std::vector<std::string>& common = {}) {
  toml::table t = toml::parse(io::to_toml(io::default_config(sc.scene)));
  for (const std::string& o : common) io::apply_override(t, o);
  for (const std::string& o : sc.overrides) io::apply_override(t, o, "study case " + sc.label);
  io::RunConfig cfg = io::parse_config(t, "study case " + sc.label);
  // Perturbation: the time-step fraction scaled by 0.625 ... 1 (docs/model.md 5.4).
  const double f = replicates > 1 ? 0.625 + 0.375 * replicate / (replicates - 1) : 1.0;
  cfg.run.dt_fraction *= f;
  return cfg;
}

struct StudyArgs {
  std::string name;
  int jobs = 0;
  int replicates = 4;
  std::string csv;
  std::string only_group;
  std::vector<std::string> set;  // overrides for every case
};

// The cases of `study` that a selects, every configuration checked.
std::vector<StudyCase> select_cases(const StudyArgs& a, const Study& study) {
  std::vector<StudyCase> cases;
  for (const StudyCase& sc : study.cases)
    if (a.only_group.empty() || sc.group == a.only_group) cases.push_back(sc);
  if (cases.empty()) throw Exit(kExitBadInput, "study: no case in group '" + a.only_group + "'");

  // Every case's configuration is checked here, in the main thread: a bad --set is exit 2
  // with the key named, not an exception in a worker.
  for (const StudyCase& sc : cases) {
    try {
      const io::RunConfig cfg = case_config(sc, 0, 1, a.set);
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

// Every case's replicates on a.jobs threads, gathered per case.
std::vector<CaseResult> run_cases(const StudyArgs& a, const std::vector<StudyCase>& cases) {
  struct Job {
    size_t case_index;
    int replicate;
  };
  std::vector<Job> jobs;
  for (size_t k = 0; k < cases.size(); ++k)
    for (int r = 0; r < a.replicates; ++r) jobs.push_back({k, r});
  std::vector<CaseResult> results(cases.size());
  std::vector<dem::Result> runs(jobs.size());
  std::vector<double> cpu(jobs.size(), 0);
  auto thread_cpu = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
  };
  std::atomic<size_t> done{0};
  std::mutex print;
  const int workers = std::max(1, a.jobs > 0 ? a.jobs : static_cast<int>(std::thread::hardware_concurrency()));
  std::fprintf(stderr, "study %s: %zu runs on %d threads\n", a.name.c_str(), jobs.size(), workers);
  parallel::for_each_index(jobs.size(), workers, [&](size_t k) {
    const StudyCase& sc = cases[jobs[k].case_index];
    const io::RunConfig cfg = case_config(sc, jobs[k].replicate, a.replicates, a.set);
    const double cpu0 = thread_cpu();
    runs[k] = dem::simulate(cfg.scene, cfg.material, cfg.run);
    cpu[k] = thread_cpu() - cpu0;
    const size_t d = ++done;
    std::lock_guard<std::mutex> lock(print);
    std::fprintf(stderr, "study %s: %zu/%zu  %s / %s  %.4g MPa  %s\n", a.name.c_str(), d,
                 jobs.size(), sc.group.c_str(), sc.label.c_str(), runs[k].peak_stress / 1e6,
                 dem::to_string(runs[k].status));
  });
  for (size_t k = 0; k < jobs.size(); ++k) {
    CaseResult& cr = results[jobs[k].case_index];
    const dem::Result& r = runs[k];
    if (r.status != dem::Status::Ok) {
      ++cr.failed;
      cr.message = r.message;
      continue;
    }
    cr.values_MPa.push_back(r.peak_stress / 1e6);
    const StudyCase& sc = cases[jobs[k].case_index];
    if (sc.scene == "bending") {
      // The same peak load through the other sections of Eq. 11 (docs/model.md 5.2).
      dem::BendingScene b = std::get<dem::BendingScene>(case_config(sc, 0, 1, a.set).scene);
      for (auto [sec, name] : {std::pair{dem::BendingSection::Nominal, "nominal"},
                               std::pair{dem::BendingSection::Envelope, "envelope"},
                               std::pair{dem::BendingSection::Tributary, "tributary"}}) {
        b.section = sec;
        cr.sections[name].push_back(r.peak_force * dem::setup_bending(b).stress_per_force / 1e6);
      }
    }
    cr.steps.push_back(r.steps);
    cr.wall_s.push_back(r.wall_s);
    cr.cpu_s.push_back(cpu[k]);
  }
  return results;
}

// The tables on stdout, the CSV to a.csv.
void print_results(const StudyArgs& a, const Study& study, const std::vector<StudyCase>& cases,
                   const std::vector<CaseResult>& results) {
  // Reference of each group: its reference case (or its first case).
  std::map<std::string, double> reference;
  for (size_t k = 0; k < cases.size(); ++k)
    if (!reference.count(cases[k].group)) reference[cases[k].group] = mean(results[k].values_MPa);
  for (size_t k = 0; k < cases.size(); ++k)
    if (cases[k].reference) reference[cases[k].group] = mean(results[k].values_MPa);
  std::printf("%s\n\n", study.description.c_str());
  std::printf("| group | case | mean (MPa) | std (MPa) | vs reference | steps | wall per run (s) | CPU per run (s) | failed |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  std::ostringstream csv;
  csv << "group,case,scene,mean_MPa,std_MPa,relative_to_reference,steps,wall_s,cpu_s,failed,values_MPa\n";
  for (size_t k = 0; k < cases.size(); ++k) {
    const CaseResult& cr = results[k];
    const double m = mean(cr.values_MPa);
    const double ref = reference[cases[k].group];
    std::vector<double> steps(cr.steps.begin(), cr.steps.end());
    if (cr.values_MPa.empty()) {  // every replicate failed: say why, print no number
      std::printf("| %s | %s | - | - | - | - | - | - | %d: %s |\n", cases[k].group.c_str(),
                  cases[k].label.c_str(), cr.failed, cr.message.c_str());
    } else {
      std::printf("| %s | %s%s | %.4f | %.4f | %+.2f %% | %.0f | %.2f | %.3f | %d |\n", cases[k].group.c_str(),
                  cases[k].label.c_str(), cases[k].reference ? " (ref)" : "", m, stdev(cr.values_MPa),
                  100 * (m / ref - 1), mean(steps), mean(cr.wall_s), mean(cr.cpu_s), cr.failed);
    }
    csv << cases[k].group << "," << cases[k].label << "," << cases[k].scene << "," << m << ","
        << stdev(cr.values_MPa) << "," << m / ref - 1 << "," << mean(steps) << "," << mean(cr.wall_s)
        << "," << mean(cr.cpu_s) << "," << cr.failed << ",";
    for (size_t v = 0; v < cr.values_MPa.size(); ++v) csv << (v ? ";" : "") << cr.values_MPa[v];
    csv << "\n";
  }
  bool any_sections = false;
  for (const CaseResult& cr : results) any_sections = any_sections || !cr.sections.empty();
  if (any_sections) {
    std::printf("\nThe same peak loads through each section of Eq. 11 (the table above uses the configured one):\n\n");
    std::printf("| group | case | nominal (MPa) | envelope (MPa) | tributary (MPa) |\n|---|---|---|---|---|\n");
    for (size_t k = 0; k < cases.size(); ++k) {
      const CaseResult& cr = results[k];
      if (cr.sections.empty()) continue;
      std::printf("| %s | %s | %.4f | %.4f | %.4f |\n", cases[k].group.c_str(), cases[k].label.c_str(),
                  mean(cr.sections.at("nominal")), mean(cr.sections.at("envelope")),
                  mean(cr.sections.at("tributary")));
    }
  }
  std::printf("\n%d replicates per case (time-step fraction x 0.625 ... 1); command: icedem study %s\n",
              a.replicates, a.name.c_str());
  if (!a.csv.empty()) {
    std::ofstream out(a.csv);
    out << csv.str();
    if (!out) throw Exit(kExitFailure, "study: cannot write " + a.csv);
  }
}

void study_command(const StudyArgs& a) {
  const auto all = studies();
  const auto it = all.find(a.name);
  if (it == all.end()) {
    std::string names;
    for (const auto& [n, s] : all) names += " " + n;
    throw Exit(kExitBadInput, "study: unknown study '" + a.name + "' (known:" + names + ")");
  }
  const std::vector<StudyCase> cases = select_cases(a, it->second);
  print_results(a, it->second, cases, run_cases(a, cases));
}

}  // namespace

void add_study_command(CLI::App& app) {
  auto a = std::make_shared<StudyArgs>();
  CLI::App* cmd = app.add_subcommand(
      "study", "Built-in convergence and sensitivity studies (quasi-static, bending-geometry, sensitivity, accuracy)");
  cmd->add_option("name", a->name, "Study name")->required();
  cmd->add_option("--jobs", a->jobs, "Worker threads (default: all cores)")->check(CLI::Range(0, 1024));
  cmd->add_option("--replicates", a->replicates, "Perturbed runs per case")->check(CLI::Range(1, 64));
  cmd->add_option("--group", a->only_group, "Run only the cases of this group");
  cmd->add_option("--csv", a->csv, "Also write the table as CSV");
  cmd->add_option("--set", a->set,
                  "KEY=VALUE applied to every case before its own overrides (repeatable)");
  cmd->callback([a] { study_command(*a); });
}

}  // namespace app
