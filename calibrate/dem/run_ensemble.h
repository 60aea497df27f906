// `icedem run --repeat N` and `--realizations N`, and icedem.run(repeat=, realizations=): one
// configuration run with the seeds seed, seed + 1, ... (each seed draws its own packing and
// imperfections, docs/model.md 5.4), and the keys the ensemble adds to the run's JSON. The CLI and
// the Python module call these, so both report the same numbers under the same keys.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "dem/packing_progress.h"
#include "dem/result.h"
#include "io/config.h"
#include "io/json.h"

namespace cal {

struct RunEnsembleOptions {
  int repeat = 1;        // --repeat: N seeds, their mean and std under "repeat"
  int realizations = 1;  // --realizations: as repeat, the mean reported as peak_stress_MPa
  int jobs = 0;          // worker threads; 0 = all cores

  bool ensemble() const { return realizations > 1; }  // the mean is the strength
  int runs() const { return ensemble() ? realizations : repeat; }
};

// Checks o against the configuration read from `file`: repeat and realizations are one ensemble
// (give one), and more than one run needs samples that differ by seed. Throws io::ConfigError.
void check_ensemble(const RunEnsembleOptions& o, const io::RunConfig& cfg, const std::string& file);

// Called after each finished run: done of n, the run's seed and its result.
using SeedDone = std::function<void(int done, int n, std::uint64_t seed, const dem::Result& r)>;

// The packing hook of the run with this seed (dem/packing_progress.h), or an empty one.
using SeedPackingHook = std::function<dem::PackingHook(std::uint64_t seed)>;

// n runs of cfg with seeds cfg.material.seed + k, on `jobs` threads (0: all cores), in seed order.
// The results do not depend on the thread count (each run is a pure function of its seed).
std::vector<dem::Result> run_seeds(const io::RunConfig& cfg, int n, int jobs,
                                   const SeedDone& done = {},
                                   const std::atomic<bool>* cancel = nullptr,
                                   const SeedPackingHook& packing = {});

// The first run that diverged, or nullptr.
const dem::Result* first_diverged(const std::vector<dem::Result>& runs);

// Each run's peak stress [MPa], in seed order.
std::vector<double> peak_values_MPa(const std::vector<dem::Result>& runs);

// The result whose fields `icedem run --json` prints: the first run's, with the ensemble mean as
// its peak stress for realizations.
dem::Result shown_result(const std::vector<dem::Result>& runs, const RunEnsembleOptions& o);

// The keys an ensemble adds after the result fields (run_ensemble_fields.h): for realizations
// peak_stress_sd_MPa, peak_stress_sem_MPa, realizations, peak_stress_cv, field_cv; for more than
// one run "repeat" {n, mean_MPa, std_MPa, values_MPa}. Nothing for one run.
void add_ensemble_keys(io::Json& j, const std::vector<dem::Result>& runs,
                       const RunEnsembleOptions& o);

}  // namespace cal
