// `icedem run FILE.toml [--set key=value ...] [--out FILE.h5] [--json] [--repeat N]`: one
// forward run of a scene (or N seeded repeats), a summary on stdout, the result in HDF5.
#include <cstdio>
#include <memory>

#include "apps/commands.h"
#include "apps/common.h"
#include "calibrate/dem/run_ensemble.h"
#include "calibrate/dem/run_ensemble_fields.h"
#include "io/result_file.h"
#include "io/result_text.h"

namespace app {

namespace {

struct RunArgs {
  std::string file;
  std::vector<std::string> overrides;
  std::string out;
  bool json = false;
  bool quiet = false;
  int repeat = 1;
  int realizations = 1;  // --realizations: as --repeat, the ensemble mean reported as the strength
  int jobs = 0;
  std::string section;
};

void run_command(const RunArgs& a) {
  cal::RunEnsembleOptions e;
  e.repeat = a.repeat;
  e.realizations = a.realizations;
  e.jobs = a.jobs;
  std::vector<std::string> overrides = a.overrides;
  if (!a.section.empty())
    for (const std::string& o : io::section_overrides(a.section)) overrides.push_back(o);
  const io::RunConfig cfg = load_run_config(a.file, overrides);
  cal::check_ensemble(e, cfg, a.file);
  std::vector<dem::Result> runs;
  if (e.runs() > 1) {
    runs = cal::run_seeds(
        cfg, e.runs(), e.jobs,
        [&](int d, int n, std::uint64_t seed, const dem::Result& r) {
          if (!a.quiet)
            std::fprintf(stderr, "run: repeat %d/%d done (seed %llu: %.4g MPa, %s)\n", d, n,
                         static_cast<unsigned long long>(seed), r.peak_stress / 1e6,
                         dem::to_string(r.status));
        },
        nullptr,
        [&](std::uint64_t seed) {
          // The packing's trials only: the runs' steps would interleave.
          return a.quiet ? dem::PackingHook{}
                         : stderr_packing_progress("run: seed " + std::to_string(seed));
        });
  } else {
    // A dem::ParameterError is bad input (app::exit_of).
    runs.push_back(
        dem::simulate(cfg.scene, cfg.material, cfg.run,
                      a.quiet ? dem::Hooks{} : stderr_progress("run " + cfg.scene_name)));
  }
  const dem::Result& r = runs.front();
  if (const dem::Result* x = cal::first_diverged(runs)) {
    // Scripts still get their one JSON object (status "diverged", the step and the reason,
    // the last healthy measurements); no result file is written.
    if (a.json) std::printf("%s\n", result_json(*x).str().c_str());
    throw Exit(kExitDiverged, x->message);
  }

  if (!a.out.empty()) {
    try {
      io::write_result_file(a.out, r, io::to_toml(cfg));
    } catch (const std::exception& e) {
      throw Exit(kExitFailure, std::string("cannot write the result: ") + e.what());
    }
  }

  if (a.json) {
    // An ensemble's strength is its mean; the other keys are the first realization's.
    io::Json j = result_json(cal::shown_result(runs, e));
    cal::add_ensemble_keys(j, runs, e);
    if (!a.out.empty()) j.add("out", a.out);
    std::printf("%s\n", j.str().c_str());
  } else {
    std::fputs(io::result_text(r).c_str(), stdout);
    std::fputs(cal::ensemble_text(cal::ensemble_runs(runs, e)).c_str(), stdout);
    if (!a.out.empty()) std::printf("  result           %s\n", a.out.c_str());
  }
  if (r.status != dem::Status::Ok)
    std::fprintf(stderr, "run: warning: %s: %s\n", dem::to_string(r.status), r.message.c_str());
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "One forward run of a scene (compression or bending)");
  cmd->add_option("file", a->file, "Scene file (TOML), e.g. examples/compression.toml")->required();
  cmd->add_option("--set", a->overrides, "Override a key: section.key=value (repeatable)");
  add_section_option(cmd, a->section);
  cmd->add_option("--out", a->out, "Write the result to this HDF5 file (and .xmf beside it)");
  cmd->add_flag("--json", a->json, "Print exactly one JSON object on stdout");
  cmd->add_flag("--quiet", a->quiet, "No progress on stderr");
  cmd->add_option("--repeat", a->repeat, "Run N seeds (seed, seed+1, ...) and report mean and std")
      ->check(CLI::Range(1, 10000));
  cmd->add_option(
         "--realizations", a->realizations,
         "Run N samples (seeds seed, seed+1, ...) and report their mean as peak_stress_MPa, with "
         "peak_stress_sd_MPa and peak_stress_sem_MPa")
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--jobs", a->jobs,
                  "Worker threads for --repeat and --realizations (default: all cores)")
      ->check(CLI::Range(0, 1024));
  cmd->callback([a] { run_command(*a); });
}

}  // namespace app
