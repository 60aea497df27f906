// Realization ensembles: a calibration point run on N samples with consecutive seeds (seed,
// seed + 1, ...), each sample a task of its own for the threads or ranks that run forward
// tasks, and the strengths reported as ensemble means with their standard errors and the
// seed-to-seed coefficient of variation (docs/calibration.md, "Random-packing ensembles").
//
// The same seeds at every point of a calibration (common random numbers): two points differ
// by their bond parameters, never by their samples, so the objective is as smooth as the
// ensemble's cascades allow, and the packings are built once per seed (dem/packing_cache.h).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/problem/objective.h"
#include "io/config.h"
#include "io/json.h"

namespace cal {

// Mean, sample standard deviation, standard error of the mean and coefficient of variation
// (sd / mean) of values; sd, sem and cv are NaN for fewer than two values.
struct EnsembleStats {
  int n = 0;
  double mean = kNaN, sd = kNaN, sem = kNaN, cv = kNaN;
};
EnsembleStats ensemble_stats(const std::vector<double>& values);

// realizations > 1 needs samples that differ by seed in every scene: else a ConfigError naming
// the scene file and "realizations". realizations < 1 is one too.
void check_realizations(int realizations, const std::vector<io::RunConfig>& scenes,
                        const std::vector<std::string>& paths);

// The edit after the point that makes task t's run: its time-step fraction (replica) and its
// seed (base_seed + realization).
SceneEdit task_edit(const SceneTask& t, const std::vector<double>& replicas,
                    std::uint64_t base_seed);

// One scene's runs (tasks in DemForward::tasks order) to one SceneRun: per realization the mean
// over the replicas, then the mean over the realizations with its standard error and CV. The
// first failed run (status not Ok, or a warning) fails the scene, its message saying which.
SceneRun reduce_scene_runs(const std::vector<SceneTask>& tasks, const std::vector<SceneRun>& runs,
                           const std::vector<double>& replicas);

// The ensemble fields of a reduced scene run into the strengths: the standard error and CV of
// that scene's strength (compression: sigma_c's, bending: sigma_f's, confined: sigma_confined's).
void take_ensemble(Strengths& s, const SceneRun& r, SceneKind scene);

// One scene run of `forward` at p with an edit after the point's: what forward.run_scene does,
// or an answer from a journal of finished runs (calibrate/workflow/run_journal.h), so that a
// killed validation resumes.
using SceneRunner = std::function<SceneRun(const DemForward& forward, SceneKind scene,
                                           const Point& p, const SceneEdit& edit)>;

// Runs every task on up to `threads` threads, the last ones (the bending runs) first; each
// through runner when given (the same run as forward.run_task), else forward.run_task.
void run_tasks_side_by_side(const DemForward& forward, const std::vector<SceneTask>& tasks,
                            std::vector<SceneRun>& runs, int threads,
                            const SceneRunner& runner = {});

// The standard errors of the fit's own ensemble means [MPa]; 0 where not known (a single run, a
// parameter file without them). The fit matched its own means to the targets, not the model's
// means: those sit within about the fit's sem of the targets, so a fresh mean differs from its
// target by the fit's sampling error and its own, and the two add in quadrature.
struct FitSems {
  double sigma_c = 0, sigma_f = 0, sigma_confined = 0;
};

// The fresh-seed check of a fit: the ensemble of `realizations` samples with seeds from
// base + seed_offset (seed_offset >= the fit's realizations: seeds the fit never saw), and
// whether each mean agrees with its target within max(tolerance, 2 sqrt(sem^2 + sem_fit^2) /
// target), sem the fresh ensemble's and sem_fit the fit's. With a sigma_confined target the
// confined prism (a compression sample: the compression seeds) is judged the same way.
struct FreshSeedCheck {
  int realizations = 0;
  std::int64_t seed_offset = 0;
  std::uint64_t first_seed_c = 0, first_seed_f = 0;
  Strengths strengths;                                  // the fresh ensemble's means, sem and cv
  double err_c = kNaN, err_f = kNaN;                    // relative errors against the targets
  double allowed_c = kNaN, allowed_f = kNaN;            // max(tolerance, 2 sem / target)
  FitSems fit;                                          // the fit's sems in the allowances
  double err_confined = kNaN, allowed_confined = kNaN;  // the same, with a sigma_confined target
  bool agrees = false;  // every error present within its allowance (a target not run: false)
  double wall_s = 0;
};
// The runs go through runner when given (see SceneRunner).
inline constexpr double kFreshSeedTolerance = 0.03;
FreshSeedCheck fresh_seed_check(const DemForward& forward, const Point& p, const Targets& targets,
                                int realizations, std::int64_t seed_offset,
                                double tolerance = kFreshSeedTolerance,
                                const SceneRunner& runner = {}, const FitSems& fit = {});

// The verdict of fresh_seed_check on strengths s that have run: out's strengths, errors,
// allowances (each target present: max(tolerance, 2 sqrt(sem^2 + sem_fit^2) / target)) and
// agrees; out's other fields are left as they are. A ratio target with one strength implies the
// other, as validate takes it.
void judge_fresh_seeds(const Strengths& s, const Targets& targets, double tolerance,
                       const FitSems& fit, FreshSeedCheck& out);

// The sems of an ensemble's means as the fresh-seed check takes them: 0 for a single run or a
// strength that did not run.
FitSems fit_sems(const Strengths& s);

// The allowance of one fresh mean: max(tolerance, 2 sqrt(sem^2 + sem_fit^2) / target); the
// tolerance alone when sem is not finite (a single run) [-].
double fresh_seed_allowance(double sem, double sem_fit, double target, double tolerance);

// The strength as engineers quote scatter: "3.012 MPa +- 0.021 (sem), CV 4.1 % over 6 seeds".
std::string scatter_text(double mean, double sem, double cv, int n);

// The ensemble keys beside a strength object: sigma_c_sem_MPa, sigma_f_sem_MPa (standard errors
// of the means), sigma_c_cv, sigma_f_cv (seed-to-seed coefficients of variation), realizations
// and field_cv (the 15-30 % range of sea ice, for comparison); sigma_confined_sem_MPa and
// sigma_confined_cv when the confined prism ran. Nothing for a single run.
void add_ensemble_keys(io::Json& j, const Strengths& s);

// The fresh-seed check as JSON: realizations, seed_offset, first seeds, the strengths with
// their ensemble keys, errors and allowances (relative_error and allowed: sigma_c, sigma_f and,
// with a sigma_confined target, sigma_confined) and agrees.
io::Json fresh_seed_json(const FreshSeedCheck& f);

// People's lines of an ensemble's strengths: each mean with its sem and CV, and the field range.
std::string ensemble_lines(const Strengths& s);

// People's lines: the strengths with sem and CV beside the field range, and the verdict.
std::string fresh_seed_text(const FreshSeedCheck& f);

// A warning when an ensemble's noise is coarser than the tolerance it replaces: a target counts
// as reached within 2 sem, and above kNoiseWarning (5 %) of a target that is no calibration.
// Empty when every 2 sem / target is below it.
inline constexpr double kNoiseWarning = 0.05;
std::string noise_warning(const Strengths& s, const Targets& t);

// The packings this process built and reused (dem/packing_cache.h): {"built", "reused",
// "build_s", "saved_s"}, and a line for people.
io::Json packing_cache_json();
std::string packing_cache_text();

// Field scatter of sea-ice strength, for comparison with the seed-to-seed CV (docs/calibration.md
// cites the source): the coefficient of variation of compressive and flexural strength in
// field and laboratory tests of sea ice.
inline constexpr double kFieldScatterCvLow = 0.15, kFieldScatterCvHigh = 0.30;

}  // namespace cal
