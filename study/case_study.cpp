#include "study/case_study.h"

#include <algorithm>
#include <atomic>
#include <ctime>
#include <filesystem>
#include <mutex>
#include <set>
#include <sstream>
#include <variant>

#include "dem/scenes/scene.h"
#include "dem/simulate.h"
#include "io/schema.h"
#include "parallel/thread_pool.h"

namespace study {

namespace {

namespace fs = std::filesystem;

// A value of t[key] of type T, or the file's error naming the key and its line.
template <class T>
T required(const toml::table& t, const std::string& file, const std::string& key,
           const std::string& what) {
  const toml::node* n = t.get(key.substr(key.rfind('.') + 1));
  if (!n) throw io::ConfigError(file, key, "missing: expected " + what);
  const auto v = n->value<T>();
  if (!v) throw io::error_at(n, file, key, io::value_text(*n) + " is not " + what);
  return *v;
}

StudyCase read_case(const toml::table& t, const std::string& file, const std::string& at) {
  std::vector<std::string> known;
  for (const char* k : {"group", "label", "scene", "set", "reference"})
    known.push_back(at + "." + k);
  io::reject_unknown_keys(t, file, known, {}, at);
  StudyCase c;
  c.group = required<std::string>(t, file, at + ".group", "a string");
  c.label = required<std::string>(t, file, at + ".label", "a string");
  c.scene = required<std::string>(t, file, at + ".scene", "a string");
  if (c.scene != "compression" && c.scene != "bending")
    throw io::error_at(t.get("scene"), file, at + ".scene",
                       io::toml_quote(c.scene) +
                           " is not allowed (allowed: \"compression\" | "
                           "\"bending\")");
  if (const toml::node* s = t.get("set")) {
    const toml::array* a = s->as_array();
    if (!a) throw io::error_at(s, file, at + ".set", "expected an array of \"KEY=VALUE\" strings");
    for (const toml::node& o : *a) {
      const auto v = o.value<std::string>();
      if (!v) throw io::error_at(&o, file, at + ".set", io::value_text(o) + " is not a string");
      c.overrides.push_back(*v);
    }
  }
  if (t.get("reference")) c.reference = required<bool>(t, file, at + ".reference", "true or false");
  return c;
}

// Every group has exactly one reference case: what "vs reference" means.
void check_references(const CaseStudy& s, const std::string& file) {
  std::map<std::string, int> refs;
  for (const StudyCase& c : s.cases) refs[c.group] += c.reference ? 1 : 0;
  for (const auto& [group, n] : refs)
    if (n != 1)
      throw io::ConfigError(file, "case",
                            "group " + io::toml_quote(group) + " has " + std::to_string(n) +
                                " cases with reference = true; it needs exactly 1");
}

}  // namespace

std::vector<std::string> case_study_names() {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(ICEDEM_STUDIES_DIR))
    if (e.path().extension() == ".toml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

CaseStudy builtin_case_study(const std::string& name) {
  return load_case_study(std::string(ICEDEM_STUDIES_DIR) + "/" + name + ".toml");
}

CaseStudy load_case_study(const std::string& file) {
  const toml::table t = io::read_toml_file(file);
  io::reject_unknown_keys(t, file, {"description", "replicates", "size_law", "case"}, {});
  CaseStudy s;
  s.name = fs::path(file).stem().string();
  s.description = required<std::string>(t, file, "description", "a string");
  s.replicates = static_cast<int>(required<int64_t>(t, file, "replicates", "an integer"));
  if (s.replicates < 1 || s.replicates > 64)
    throw io::error_at(t.get("replicates"), file, "replicates",
                       std::to_string(s.replicates) + " is outside the allowed range [1, 64]");
  s.size_law = required<bool>(t, file, "size_law", "true or false");
  const toml::array* cases = t.get("case") ? t.get("case")->as_array() : nullptr;
  if (!cases || cases->empty())
    throw io::ConfigError(file, "case", "expected one [[case]] table or more");
  for (size_t i = 0; i < cases->size(); ++i) {
    const std::string at = "case[" + std::to_string(i) + "]";
    const toml::table* c = (*cases)[i].as_table();
    if (!c) throw io::error_at(&(*cases)[i], file, at, "expected a table");
    s.cases.push_back(read_case(*c, file, at));
  }
  check_references(s, file);
  return s;
}

io::RunConfig case_config(const StudyCase& sc, int replicate, int replicates,
                          const std::vector<std::string>& common) {
  toml::table t = toml::parse(io::to_toml(io::default_config(sc.scene)));
  for (const std::string& o : common) io::apply_override(t, o);
  for (const std::string& o : sc.overrides) io::apply_override(t, o, "study case " + sc.label);
  io::RunConfig cfg = io::parse_config(t, "study case " + sc.label);
  const double f = replicates > 1 ? 0.625 + 0.375 * replicate / (replicates - 1) : 1.0;
  cfg.run.dt_fraction *= f;
  return cfg;
}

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

namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double scene_diameter(const io::RunConfig& cfg) {
  return std::visit([](const auto& s) { return s.diameter; }, cfg.scene);
}

// A case's geometry: its diameter and each section rule's reading of it. The replicates of a case
// differ by their time-step fraction alone, so one setup serves them all.
struct CaseGeometry {
  double diameter_mm = 0;
  std::vector<RuleSection> sections;
};

CaseGeometry case_geometry(const StudyCase& sc, const std::vector<std::string>& common) {
  const io::RunConfig cfg = case_config(sc, 0, 1, common);
  return {1e3 * scene_diameter(cfg), rule_sections(cfg)};
}

// Adds one finished run to its case: the strength, the same peak load through each section rule
// (and its CSV rows), the steps and times.
void gather(CaseResult& cr, const StudyCase& sc, int replicate, const CaseGeometry& geometry,
            const dem::Result& r, double cpu_s, std::ostringstream& csv) {
  if (r.status != dem::Status::Ok) {
    ++cr.failed;
    cr.message = r.message;
    return;
  }
  cr.values_MPa.push_back(r.peak_stress / 1e6);
  cr.diameter_mm = geometry.diameter_mm;
  for (const RuleSection& rs : geometry.sections) {
    cr.sections[rs.rule].push_back(r.peak_force * rs.stress_per_force / 1e6);
    csv << sc.group << "," << sc.label << "," << sc.scene << "," << cr.diameter_mm << ","
        << replicate << "," << rs.rule << "," << r.peak_force * rs.stress_per_force / 1e6 << ","
        << r.peak_force << "," << 1e3 * rs.width << "," << 1e3 * rs.height << "," << r.particles
        << "," << r.steps << "," << cpu_s << "\n";
  }
  cr.steps.push_back(r.steps);
  cr.wall_s.push_back(r.wall_s);
  cr.cpu_s.push_back(cpu_s);
}

}  // namespace

CaseRuns run_cases(const std::vector<StudyCase>& cases, int replicates,
                   const std::vector<std::string>& common, int threads,
                   const CaseProgress& progress, const std::atomic<bool>* cancel,
                   const CasePacking& packing) {
  struct Job {
    size_t case_index;
    int replicate;
  };
  std::vector<Job> jobs;
  for (size_t k = 0; k < cases.size(); ++k)
    for (int r = 0; r < replicates; ++r) jobs.push_back({k, r});
  std::vector<dem::Result> runs(jobs.size());
  std::vector<double> cpu(jobs.size(), 0);
  std::atomic<size_t> done{0};
  std::mutex print;
  parallel::for_each_index(jobs.size(), threads, [&](size_t k) {
    const StudyCase& sc = cases[jobs[k].case_index];
    const io::RunConfig cfg = case_config(sc, jobs[k].replicate, replicates, common);
    const double cpu0 = thread_cpu_s();
    dem::Hooks hooks;
    hooks.cancel = cancel;
    if (packing) hooks.packing = packing(sc, cfg.material.seed);
    runs[k] = dem::simulate(cfg.scene, cfg.material, cfg.run, hooks);
    cpu[k] = thread_cpu_s() - cpu0;
    const size_t d = ++done;
    std::lock_guard<std::mutex> lock(print);
    if (progress) progress(d, jobs.size(), sc, runs[k]);
  });
  CaseRuns out;
  out.results.resize(cases.size());
  std::ostringstream csv;
  csv << "group,case,scene,diameter_mm,replicate,section,sigma_MPa,peak_force_N,"
         "section_width_mm,section_height_mm,particles,steps,cpu_s\n";
  std::vector<CaseGeometry> geometry;
  for (const StudyCase& sc : cases) geometry.push_back(case_geometry(sc, common));
  for (size_t k = 0; k < jobs.size(); ++k) {
    const size_t c = jobs[k].case_index;
    gather(out.results[c], cases[c], jobs[k].replicate, geometry[c], runs[k], cpu[k], csv);
  }
  out.sections_csv = csv.str();
  return out;
}

}  // namespace study
