// The built-in convergence and sensitivity studies of `icedem study NAME` (quasi-static,
// bending-geometry, sensitivity, accuracy, particle-size) as data: one file each in
// study/studies/NAME.toml, a description, a replicate count and cases, each case a scene's
// defaults plus overrides, compared within its group against the group's reference case. The
// runner runs every case at several perturbed time-step fractions (docs/model.md 5.4: a perfect
// lattice fails by a cascade, so single runs scatter by a percent or two).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "dem/packing_progress.h"
#include "dem/result.h"
#include "io/config.h"

namespace study {

struct StudyCase {
  std::string group;  // cases in a group are compared with the group's reference
  std::string label;
  std::string scene;  // "compression" | "bending": whose defaults the overrides go on
  std::vector<std::string> overrides;
  bool reference = false;
};

struct CaseStudy {
  std::string name;  // the file's stem
  std::string description;
  std::vector<StudyCase> cases;
  int replicates = 4;     // runs per case unless --replicates says otherwise
  bool size_law = false;  // fit sigma(D) per group (a scene) and section rule
};

// The shipped study files (ICEDEM_STUDIES_DIR), by name, sorted.
std::vector<std::string> case_study_names();
// Reads study/studies/NAME.toml of a name case_study_names() lists.
CaseStudy builtin_case_study(const std::string& name);
// Reads a study file strictly: an unknown key, a missing or mistyped one, a scene other than
// compression or bending, a replicate count outside [1, 64], no cases, or a group without
// exactly one reference is an io::ConfigError naming the file, the key and its line.
CaseStudy load_case_study(const std::string& path);

// The configuration of one run: the scene's defaults, `common` (--set, so that a case's own
// overrides win: a whole study can be run on a coarser sample), the case's overrides, and the
// time-step fraction scaled by 0.625 ... 1 over the replicates (docs/model.md 5.4).
io::RunConfig case_config(const StudyCase& sc, int replicate, int replicates,
                          const std::vector<std::string>& common = {});

// One section rule's reading of a case's geometry.
struct RuleSection {
  std::string rule;
  double stress_per_force = 0;   // [1/m^2]
  double width = 0, height = 0;  // [m]
};
// Each rule's section for a configuration's scene (the particles, not a run, decide it).
std::vector<RuleSection> rule_sections(const io::RunConfig& cfg);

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

// One finished run, for the progress line: done of total, its case, its result.
using CaseProgress =
    std::function<void(size_t done, size_t total, const StudyCase& sc, const dem::Result& r)>;

// The packing hook of a run (dem/packing_progress.h): its case and its seed.
using CasePacking = std::function<dem::PackingHook(const StudyCase& sc, std::uint64_t seed)>;

struct CaseRuns {
  std::vector<CaseResult> results;  // one per case, in order
  std::string sections_csv;         // every run's strength under each rule, a row per rule
};

// Every case's replicates on `threads` threads, gathered per case. The results do not depend
// on the thread count (each run is a pure function of its configuration). Setting *cancel stops
// the runs in flight (dem::Hooks::cancel); the results are then incomplete. A random sample's
// packing reports its trials through packing (observing only).
CaseRuns run_cases(const std::vector<StudyCase>& cases, int replicates,
                   const std::vector<std::string>& common, int threads,
                   const CaseProgress& progress = {}, const std::atomic<bool>* cancel = nullptr,
                   const CasePacking& packing = {});

}  // namespace study
