// `icedem run FILE.toml [--set key=value ...] [--out FILE.h5] [--json] [--repeat N]`: one
// forward run of a scene (or N seeded repeats), a summary on stdout, the result in HDF5.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <memory>

#include "apps/commands.h"
#include "apps/common.h"
#include "calibrate/dem/ensemble.h"
#include "io/result_file.h"
#include "parallel/thread_pool.h"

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

// N runs with seeds seed, seed + 1, ...: each seed draws its own imperfections (docs/model.md 5.4).
std::vector<dem::Result> run_repeats(const io::RunConfig& base, int n, int jobs, bool quiet) {
  std::vector<dem::Result> out(n);
  std::atomic<int> done{0};
  const auto count = static_cast<std::size_t>(n);
  parallel::for_each_index(count, parallel::threads_for(jobs, count), [&](std::size_t k) {
    io::RunConfig c = base;
    c.material.seed = base.material.seed + static_cast<std::uint64_t>(k);
    dem::Hooks hooks;  // the packing's trials only: the runs' steps would interleave
    if (!quiet)
      hooks.packing = stderr_packing_progress("run: seed " + std::to_string(c.material.seed));
    out[k] = dem::simulate(c.scene, c.material, c.run, hooks);
    const int d = ++done;
    if (!quiet)
      std::fprintf(stderr, "run: repeat %d/%d done (seed %llu: %.4g MPa, %s)\n", d, n,
                   static_cast<unsigned long long>(c.material.seed), out[k].peak_stress / 1e6,
                   dem::to_string(out[k].status));
  });
  return out;
}

void run_command(RunArgs a) {
  if (a.realizations > 1 && a.repeat > 1)
    throw Exit(kExitBadInput, "run: --repeat and --realizations are the same ensemble; give one");
  const bool ensemble = a.realizations > 1;
  if (ensemble) a.repeat = a.realizations;
  std::vector<std::string> overrides = a.overrides;
  if (!a.section.empty())
    for (const std::string& o : io::section_overrides(a.section)) overrides.push_back(o);
  const io::RunConfig cfg = load_run_config(a.file, overrides);
  if (a.repeat > 1 && !io::seed_varies_sample(cfg))
    throw Exit(
        kExitBadInput,
        a.file + (ensemble ? ": --realizations " : ": --repeat ") + std::to_string(a.repeat) +
            " needs samples that differ by seed: a random packing (lattice = \"random\"), "
            "imperfections.position_jitter > 0 or imperfections.weibull_modulus >= 1 (a perfect "
            "lattice repeats itself exactly)");
  std::vector<dem::Result> runs;
  if (a.repeat > 1) {
    runs = run_repeats(cfg, a.repeat, a.jobs, a.quiet);
  } else {
    runs.push_back(
        run_forward(cfg, a.quiet ? dem::Hooks{} : stderr_progress("run " + cfg.scene_name)));
  }
  const dem::Result& r = runs.front();
  for (const dem::Result& x : runs)
    if (x.status == dem::Status::Diverged) {
      // Scripts still get their one JSON object (status "diverged", the step and the reason,
      // the last healthy measurements); no result file is written.
      if (a.json) std::printf("%s\n", result_json(x).str().c_str());
      throw Exit(kExitDiverged, x.message);
    }

  if (!a.out.empty()) {
    try {
      io::write_result_file(a.out, r, io::to_toml(cfg));
    } catch (const std::exception& e) {
      throw Exit(kExitFailure, std::string("cannot write the result: ") + e.what());
    }
  }

  std::vector<double> values;
  for (const dem::Result& x : runs) values.push_back(x.peak_stress / 1e6);
  const cal::EnsembleStats stats = cal::ensemble_stats(values);
  const double mean = stats.mean, sd = values.size() > 1 ? stats.sd : 0;

  if (a.json) {
    // An ensemble's strength is its mean; the other keys are the first realization's.
    dem::Result shown = r;
    if (ensemble) shown.peak_stress = mean * 1e6;
    io::Json j = result_json(shown);
    if (ensemble) {
      j.add("peak_stress_sd_MPa", sd)
          .add("peak_stress_sem_MPa", stats.sem)
          .add("realizations", a.realizations)
          .add("peak_stress_cv", stats.cv)
          .add("field_cv", std::vector<double>{cal::kFieldScatterCvLow, cal::kFieldScatterCvHigh});
    }
    if (a.repeat > 1) {
      io::Json rep;
      rep.add("n", a.repeat).add("mean_MPa", mean).add("std_MPa", sd).add("values_MPa", values);
      j.add("repeat", rep);
    }
    if (!a.out.empty()) j.add("out", a.out);
    std::printf("%s\n", j.str().c_str());
  } else {
    std::fputs(result_summary(r).c_str(), stdout);
    if (a.repeat > 1)
      std::printf(
          "  %s %d seeds: mean %.4g MPa, std %.3g MPa, sem %.3g MPa, seed-to-seed CV %.2g %% "
          "(field tests of sea ice: %.0f-%.0f %%)\n",
          ensemble ? "realizations   " : "repeats        ", a.repeat, mean, sd, stats.sem,
          100 * stats.cv, 100 * cal::kFieldScatterCvLow, 100 * cal::kFieldScatterCvHigh);
    if (!a.out.empty()) std::printf("  result          %s\n", a.out.c_str());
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
