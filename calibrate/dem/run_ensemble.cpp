#include "calibrate/dem/run_ensemble.h"

#include "calibrate/dem/ensemble.h"
#include "dem/simulate.h"
#include "parallel/thread_pool.h"

namespace cal {

void check_ensemble(const RunEnsembleOptions& o, const io::RunConfig& cfg,
                    const std::string& file) {
  if (o.realizations > 1 && o.repeat > 1)
    throw io::ConfigError("", "",
                          "run: --repeat and --realizations are the same ensemble; give one");
  if (o.runs() > 1 && !io::seed_varies_sample(cfg))
    throw io::ConfigError(
        file, "",
        (o.ensemble() ? "--realizations " : "--repeat ") + std::to_string(o.runs()) +
            " needs samples that differ by seed: a random packing (lattice = \"random\"), "
            "imperfections.position_jitter > 0 or imperfections.weibull_modulus >= 1 (a perfect "
            "lattice repeats itself exactly)");
}

std::vector<dem::Result> run_seeds(const io::RunConfig& cfg, int n, int jobs, const SeedDone& done,
                                   const std::atomic<bool>* cancel,
                                   const SeedPackingHook& packing) {
  std::vector<dem::Result> out(n);
  std::atomic<int> finished{0};
  const auto count = static_cast<std::size_t>(n);
  parallel::for_each_index(count, parallel::threads_for(jobs, count), [&](std::size_t k) {
    io::RunConfig c = cfg;
    c.material.seed = cfg.material.seed + static_cast<std::uint64_t>(k);
    dem::Hooks hooks;
    hooks.cancel = cancel;
    if (packing) hooks.packing = packing(c.material.seed);
    out[k] = dem::simulate(c.scene, c.material, c.run, hooks);
    const int d = ++finished;
    if (done) done(d, n, c.material.seed, out[k]);
  });
  return out;
}

const dem::Result* first_diverged(const std::vector<dem::Result>& runs) {
  for (const dem::Result& r : runs)
    if (r.status == dem::Status::Diverged) return &r;
  return nullptr;
}

std::vector<double> peak_values_MPa(const std::vector<dem::Result>& runs) {
  std::vector<double> values;
  for (const dem::Result& r : runs) values.push_back(r.peak_stress / 1e6);
  return values;
}

dem::Result shown_result(const std::vector<dem::Result>& runs, const RunEnsembleOptions& o) {
  dem::Result shown = runs.front();
  if (o.ensemble()) shown.peak_stress = ensemble_stats(peak_values_MPa(runs)).mean * 1e6;
  return shown;
}

}  // namespace cal
