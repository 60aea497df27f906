// `icedem study NAME [--jobs N] [--replicates N] [--csv FILE]`: built-in convergence and
// sensitivity studies of the two scenes. Each case is the scene's defaults plus overrides, run
// at several perturbed time-step fractions (docs/model.md 5.4: a perfect lattice fails by a
// cascade, so single runs scatter by a percent or two); the table gives the mean, the scatter, the
// change against a reference case, the steps and the wall time per run. Every run's peak load is
// also read through each section rule (the peak force does not depend on it; --sections-csv FILE),
// and the particle-size study fits a size law sigma(D) to each scene and rule.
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
  int replicates = 4;     // runs per case unless --replicates says otherwise
  bool size_law = false;  // fit sigma(D) per group (a scene) and section rule
};

StudyCase c(std::string group, std::string label, std::string scene, std::vector<std::string> o,
            bool ref = false) {
  return {std::move(group), std::move(label), std::move(scene), std::move(o), ref};
}

std::string number_label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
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
    Study g{
        "Three-point bending geometry (docs/model.md 5.2): stacking, span, tool radius, "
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
      g.cases.push_back(c("particle size", "D " + std::to_string(static_cast<int>(d)) + " mm",
                          "bending", {"bending.diameter_mm=" + std::to_string(d)}, d == 8.0));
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
                                            sec + "approach_speed_m_s=" + slow,
                                            "run.dt_fraction=0.4"};
      a.cases.push_back(c(scene, "reference (slow, dt 0.4)", scene, ref, true));
      a.cases.push_back(c(scene, "defaults", scene, {}));
      a.cases.push_back(c(
          scene, "2x loading speed", scene,
          {sec + "loading_speed_m_s=" + std::string(scene == "compression" ? "0.025" : "0.0125")}));
      a.cases.push_back(c(scene, "no fast approach", scene,
                          {sec + "approach_speed_m_s=" +
                           std::string(scene == "compression" ? "0.0125" : "0.00625")}));
      a.cases.push_back(c(scene, "dt_fraction 0.4", scene, {"run.dt_fraction=0.4"}));
      a.cases.push_back(c(scene, "stop_fraction 0.8", scene, {"run.stop_fraction=0.8"}));
      a.cases.push_back(c(scene, "local damping 0.9", scene, {"run.local_damping=0.9"}));
      // Mass scaling at fixed tool speeds: with the speeds scaled to the material, a denser
      // sample is loaded more slowly and the run is the same dimensionless problem.
      a.cases.push_back(c(scene, "density x4 (mass scaling)", scene,
                          {"material.density_kg_m3=3680", sec + "loading_speed_scaling=none"}));
      // Further knobs: each one default moved towards cheaper or dearer.
      const bool comp = scene == "compression";
      a.cases.push_back(
          c(scene, "0.5x loading speed", scene,
            {sec + "loading_speed_m_s=" + std::string(comp ? "0.00625" : "0.003125")}));
      a.cases.push_back(c(scene, "4x loading speed", scene,
                          {sec + "loading_speed_m_s=" + std::string(comp ? "0.05" : "0.025")}));
      a.cases.push_back(c(scene, "approach 0.1 m/s", scene, {sec + "approach_speed_m_s=0.1"}));
      a.cases.push_back(c(scene, "approach 0.2 m/s", scene, {sec + "approach_speed_m_s=0.2"}));
      a.cases.push_back(c(scene, "dt_fraction 0.9", scene, {"run.dt_fraction=0.9"}));
      a.cases.push_back(c(scene, "dt_fraction 0.95", scene, {"run.dt_fraction=0.95"}));
      a.cases.push_back(c(scene, "stop_fraction 0.9", scene, {"run.stop_fraction=0.9"}));
      a.cases.push_back(c(scene, "local damping 0.5", scene, {"run.local_damping=0.5"}));
      a.cases.push_back(c(scene, "density x16 (mass scaling)", scene,
                          {"material.density_kg_m3=14720", sec + "loading_speed_scaling=none"}));
      // Particle size changes the model, not only its numerics: listed for the cost it saves.
      a.cases.push_back(c(scene, comp ? "D 25 mm (coarser)" : "D 20 mm (coarser)", scene,
                          {sec + "diameter_mm=" + std::string(comp ? "25" : "20")}));
    }
    s["accuracy"] = a;
  }
  {
    // One run per size gives all three section rules (the peak force does not depend on the
    // rule). Compression in the paper's 100 x 75 x 228.6 mm box, bending in its 52 x 60 mm
    // beam: which rule's strength settles as D shrinks (docs/reproduction.md, section 3).
    Study z{
        "Particle size: sigma_c and sigma_f against D under each section rule, with a fitted size "
        "law.",
        {},
        1,
        true};
    for (double d : {20.0, 14.0, 10.0, 7.0, 5.0})
      z.cases.push_back(c("compression", "D " + number_label(d) + " mm", "compression",
                          {"compression.diameter_mm=" + number_label(d)}, d == 5.0));
    for (double d : {16.0, 12.0, 10.0, 8.0, 6.0})
      z.cases.push_back(c("bending", "D " + number_label(d) + " mm", "bending",
                          {"bending.diameter_mm=" + number_label(d)}, d == 6.0));
    s["particle-size"] = z;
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
  std::map<std::string, std::vector<double>> sections;  // strength under each section rule [MPa]
  double diameter_mm = 0;
};

// What one section rule makes of a case's geometry.
struct RuleSection {
  std::string rule;
  double stress_per_force = 0;   // [1/m^2]
  double width = 0, height = 0;  // [m]
};

// Each rule's section for a configuration's scene (the particles, not a run, decide it).
std::vector<RuleSection> rule_sections(const io::RunConfig& cfg) {
  const dem::Imperfection imp{cfg.material.position_jitter, cfg.material.seed};
  std::vector<RuleSection> out;
  for (const std::string& name : io::section_rule_names()) {
    const auto rule = static_cast<dem::SectionRule>(out.size());
    const dem::SceneSetup s = std::visit(
        [&](auto scene) {
          scene.section = rule;
          if constexpr (std::is_same_v<decltype(scene), dem::CompressionScene>)
            return dem::setup_compression(scene, imp);
          else
            return dem::setup_bending(scene, imp);
        },
        cfg.scene);
    out.push_back({name, s.stress_per_force, s.section_width, s.section_height});
  }
  return out;
}

double scene_diameter(const io::RunConfig& cfg) {
  return std::visit([](const auto& s) { return s.diameter; }, cfg.scene);
}

double mean(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x / v.size();
  return v.empty() ? NAN : m;
}
// The sample standard deviation (cal::ensemble_stats); 0 for fewer than two values.
double stdev(const std::vector<double>& v) {
  return v.size() < 2 ? 0 : cal::ensemble_stats(v).sd;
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

// Least-squares line y = a + b x, with r^2 and the largest |residual| / y.
struct LineFit {
  double a = NAN, b = NAN, r2 = NAN, max_rel = NAN;
};
LineFit fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  LineFit f;
  const size_t n = x.size();
  if (n < 2) return f;
  const double mx = mean(x), my = mean(y);
  double sxx = 0, sxy = 0, syy = 0;
  for (size_t i = 0; i < n; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
    syy += (y[i] - my) * (y[i] - my);
  }
  if (sxx == 0) return f;
  f.b = sxy / sxx;
  f.a = my - f.b * mx;
  double ss = 0;
  f.max_rel = 0;
  for (size_t i = 0; i < n; ++i) {
    const double res = y[i] - (f.a + f.b * x[i]);
    ss += res * res;
    f.max_rel = std::max(f.max_rel, std::abs(res / y[i]));
  }
  f.r2 = syy > 0 ? 1 - ss / syy : 1;
  return f;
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
      const LineFit lin = fit_line(d, s), pw = fit_line(ld, ls);
      std::printf(
          "| %s | %s | %zu | %.4f -> %.4f | %+.1f %% | %.4f | %.4g | %.4f | %.2f %% | %.4f | %.4f "
          "|\n",
          g.c_str(), rule.c_str(), pts.size(), s.front(), s.back(),
          100 * (s.back() / s.front() - 1), lin.a, lin.b / lin.a, lin.r2, 100 * lin.max_rel, pw.b,
          pw.r2);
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
std::vector<StudyCase> select_cases(const StudyArgs& a, const Study& study) {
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
  std::ostringstream sections_csv;
  sections_csv << "group,case,scene,diameter_mm,replicate,section,sigma_MPa,peak_force_N,"
                  "section_width_mm,section_height_mm,particles,steps,cpu_s\n";
  std::vector<dem::Result> runs(jobs.size());
  std::vector<double> cpu(jobs.size(), 0);
  auto thread_cpu = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
  };
  std::atomic<size_t> done{0};
  std::mutex print;
  const int workers =
      std::max(1, a.jobs > 0 ? a.jobs : static_cast<int>(std::thread::hardware_concurrency()));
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
    // The same peak load through each section rule.
    const io::RunConfig cfg = case_config(sc, jobs[k].replicate, a.replicates, a.set);
    cr.diameter_mm = 1e3 * scene_diameter(cfg);
    for (const RuleSection& rs : rule_sections(cfg)) {
      cr.sections[rs.rule].push_back(r.peak_force * rs.stress_per_force / 1e6);
      if (!a.sections_csv.empty())
        sections_csv << sc.group << "," << sc.label << "," << sc.scene << "," << cr.diameter_mm
                     << "," << jobs[k].replicate << "," << rs.rule << ","
                     << r.peak_force * rs.stress_per_force / 1e6 << "," << r.peak_force << ","
                     << 1e3 * rs.width << "," << 1e3 * rs.height << "," << r.particles << ","
                     << r.steps << "," << cpu[k] << "\n";
    }
    cr.steps.push_back(r.steps);
    cr.wall_s.push_back(r.wall_s);
    cr.cpu_s.push_back(cpu[k]);
  }
  if (!a.sections_csv.empty()) {
    std::ofstream out(a.sections_csv);
    out << sections_csv.str();
    if (!out) throw Exit(kExitFailure, "study: cannot write " + a.sections_csv);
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
  const auto all = studies();
  const auto it = all.find(a.name);
  if (it == all.end()) {
    std::string names;
    for (const auto& [n, s] : all) names += " " + n;
    names += " resolution";
    throw Exit(kExitBadInput, "study: unknown study '" + a.name + "' (known:" + names + ")");
  }
  // The study's own replicate count unless --replicates, and --section as overrides of both
  // scenes after every --set.
  StudyArgs plan = a;
  if (plan.replicates <= 0) plan.replicates = it->second.replicates;
  if (!plan.section.empty())
    for (const std::string& o : io::section_overrides(plan.section)) plan.set.push_back(o);
  const std::vector<StudyCase> cases = select_cases(plan, it->second);
  print_results(plan, it->second, cases, run_cases(plan, cases));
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
