// The calibration problem as a user writes it (examples/calibrate.toml) and the driver that
// solves it. Owns: reading the TOML calibration file (strict: an unknown key, a wrong type or a
// value out of range is an io::ConfigError naming the file, the key and the allowed values),
// writing it back with every key (to_toml), turning it into the pieces of calibrate/ (targets,
// parameter space under the constraint, DEM forward model, fingerprint), and run_calibration():
// physics-aware start, optimiser, sensitivity, feasibility verdict (calibration_run.cpp).
//
// Identifiability (docs/model.md 9): two targets cannot fix sigma_n^b, alpha and mu_b together. The
// [constraint] section fixes one of alpha and mu_b; the default depends on the packing
// (resolve_constraint): alpha = 1 on the paper's lattices, mu_b = 0 on random packings.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/problem/choices.h"
#include "calibrate/problem/method_defaults.h"
#include "calibrate/problem/objective.h"
#include "calibrate/problem/parameters.h"
#include "calibrate/solvers/fit.h"
#include "calibrate/solvers/scaling_method.h"
#include "calibrate/workflow/journal.h"
#include "io/schema.h"

namespace cal {

struct ResponseTable;

// One free-parameter entry, [parameters.<name>].
struct ParamEntry {
  double lower = 0, upper = 1;  // bounds, in the parameter's unit
  double initial = 0.5;         // the naive start (start = "initial"), inside the bounds
  bool log = false;             // the optimiser's unit box maps to log(value)
  bool fixed = false;           // fixed at value (the constraint fixes alpha or mu_b this way)
  double value = 0;
};

struct CalibrationConfig {
  std::string file;  // the file it came from; "" = built-in defaults (relative paths: cwd)

  // [targets]: a dataset's statistics, then explicit values (0 = not a target) on top.
  std::string dataset;  // "" | "bohai-mean" | "bohai-max"
  double sigma_c_MPa = 0, sigma_f_MPa = 0, ratio = 0;
  // The compression test's modulus, fitted by the particle E before the strengths
  // (calibrate/workflow/modulus_fit.h); 0 = not a target.
  double modulus_GPa = 0;
  double weight_sigma_c = 1, weight_sigma_f = 1, weight_ratio = 1;
  // The confined prism's axial strength (scenes.confined, docs/model.md 5.8); 0 = not a target.
  double sigma_confined_MPa = 0, weight_sigma_confined = 1;
  double scatter = method_defaults::kScatter;  // relative 1-sigma of each target, for sigma

  // [scenes]: base run configurations ("" = examples/ of the source tree) and overrides
  // applied to both, in `icedem run --set` form.
  std::string compression, bending;
  std::string confined;  // the confined prism, loaded only for a sigma_confined target
  std::vector<std::string> set;
  // The section rule of both tests, applied after `set`: one rule for sigma_c and sigma_f.
  std::string section = "tributary";
  // The resolution of both tests, applied after `set`: 0 = the bases' diameters; N = spheres
  // across each section's shorter side (compression.spheres_across, bending.spheres_across).
  double spheres_across = 0;
  // Empty: one run per scene and point. Else each point is the mean over runs at these
  // time-step fractions (docs/model.md 5.4), at that many times the cost.
  std::vector<double> replica_dt_fractions;
  // Samples per test and point (seeds seed, seed + 1, ...): the strengths are ensemble means
  // (calibrate/dem/ensemble.h).
  int realizations = 1;

  // [constraint]: fix alpha or mu_b at value, or none (then [parameters] decides); Auto is
  // resolved from the scenes by resolve_constraint() before the problem is built.
  Fix fix = Fix::Auto;
  double fix_value = 1.0;

  // [parameters.*]. The initial values are the naive start (Table 1).
  ParamEntry sigma_n{0.05, 5.0, 0.74, true, false, 0.74};
  ParamEntry alpha{0.1, 10.0, 0.5, true, false, 0.5};
  ParamEntry mu_b{0.0, 1.0, 0.0, false, false, 0.0};

  // [method]
  Method method = Method::Scaling;       // Scaling, or one of cal::fit_methods()
  StartRule start = StartRule::Scaling;  // see run_calibration
  int start_evaluations = 2;             // start = "scaling": iterations before the optimiser
  // The defaults are calibrate/problem/method_defaults.h's, the solvers' own.
  int max_evaluations = method_defaults::kMaxEvaluations;  // start included
  double rel_tolerance = method_defaults::kRelTolerance;
  double fd_step = method_defaults::kFdStep;
  double secant_min_step = method_defaults::kSecantMinStep;
  int threads = method_defaults::kThreads;
  int seed = method_defaults::kSeed;
  double initial_step = method_defaults::kInitialStep;
  double global_share = method_defaults::kGlobalShare;
  int restarts = method_defaults::kRestarts;
  bool sensitivity = true;  // Jacobian at the result (calibrate/solvers/sensitivity.h)
  SensitivityStencil sensitivity_stencil = SensitivityStencil::Auto;

  // [validate]: forward validation of a fit (`--validate`, `icedem validate`).
  std::vector<double> dt_fractions = {0.7, 0.75, 0.85};
  std::vector<double> speed_factors;     // loading speeds times these
  std::vector<double> diameter_factors;  // particle diameters times these
  int seeds = 0;                         // seeded repeats with position jitter
  double position_jitter = 0.0005;  // fraction of D, for the seeded repeats (= ValidationOptions')

  // [posterior]: `calibrate --posterior` (calibrate/solvers/posterior.h, docs/calibration.md 8);
  // the defaults are PosteriorOptions'.
  double posterior_scatter_c = 0, posterior_scatter_f = 0;  // relative 1-sigma; 0 = scatter
  double posterior_model_scatter = 0;  // relative 1-sigma of a forward strength at a point
  int posterior_design_points = 8;
  double posterior_design_width = 0.15;
  int posterior_iterations = 3, posterior_batch = 6, posterior_predictive = 8;
  int posterior_samples = 20000;

  // `--table`: a response table (calibrate/workflow/response_table.h, checked against the scenes
  // and the constraint by start_from_table) whose answer for the targets is the start of the
  // scaling method and of the other methods' start rules. Not a file key: null = none.
  std::shared_ptr<const ResponseTable> table_start;
  // The slopes of log(sigma_c / sigma_n^b) and log(sigma_f / sigma_n^b) in the free shape
  // parameter, for the scaling method's first step until it has a secant of its own (in place of
  // Eqs. 12-13 or the probe step; a table's slopes take precedence). `study resolution` passes
  // the previous size's. Not a file key: none = none.
  std::optional<std::array<double, 2>> start_log_slopes;

  // [fitted]: a parameter set to validate (written by calibrate into its result); 0 = absent.
  double fitted_sigma_n = 0, fitted_alpha = 0, fitted_mu_b = -1;
  // The standard errors of the fit's ensemble means [MPa] (realizations > 1); 0 = not known.
  double fitted_sem_c = 0, fitted_sem_f = 0, fitted_sem_confined = 0;
  bool has_fitted() const { return fitted_sigma_n > 0 && fitted_alpha > 0 && fitted_mu_b >= 0; }
  Point fitted_point() const;

  // Every key in its range (calibration_fields()), then the cross-field rules (bounds ordered,
  // initial inside, ...); throws io::ConfigError naming file and key.
  void validate() const;
};

// The schema of the calibration file: one row per key (section, key, member, unit, range, doc),
// in file order. Reading, validate(), to_toml, the reference and the example come from it.
std::span<const io::Field<CalibrationConfig>> calibration_fields();
// The calibration keys as markdown tables, one per section (docs/reference.md).
std::string calibration_reference();

// Reads and validates a calibration file; throws io::ConfigError (file, key, detail).
CalibrationConfig load_calibration(const std::string& path);
CalibrationConfig parse_calibration(const toml::table& t, const std::string& file);
// Every key with its value and a comment; parse_calibration(to_toml(c)) == c.
std::string to_toml(const CalibrationConfig& c);

// The methods run_calibration accepts: "scaling" and cal::fit_methods().
std::vector<std::string> calibration_methods();

// The pieces of the problem. Targets: the dataset's values with explicit ones on top (throws
// io::ConfigError for an unknown dataset). The space lists sigma_n_MPa, alpha and mu_b, the
// constraint's parameter fixed.
Targets make_targets(const CalibrationConfig& c);
// constraint.fix = "auto" (the default) made concrete for the scenes, once every scene override
// is in: alpha = 1 when both tests are lattices (the paper's choice, which reaches the Bohai
// targets there, docs/calibration.md 1), mu_b = 0 when either is a random packing (alpha = 1
// cannot reach the field ratios there, docs/calibration.md 10), none with a sigma_confined target
// (three tests fix the three unknowns). Other values are kept.
void resolve_constraint(CalibrationConfig& c);
void resolve_constraint(CalibrationConfig& c, const DemForward& forward);
void resolve_constraint(CalibrationConfig& c, bool random_packing);
// method.name = "scaling" (the default) made concrete for three targets with constraint none:
// the scaling method is a 1-D root find in one shape parameter, so such a problem takes
// method_defaults::kThreeTargetMethod. Other methods and problems are kept.
void resolve_method(CalibrationConfig& c);
// The space under the constraint; "auto" unresolved (a forward of the user's, no scenes) is the
// lattice default, alpha = 1.
ParameterSpace make_space(const CalibrationConfig& c);
// Base paths resolved against the calibration file's directory ("" = the examples).
std::string compression_path(const CalibrationConfig& c);
std::string bending_path(const CalibrationConfig& c);
std::string confined_path(const CalibrationConfig& c);
// The overrides both bases get: `set`, then the section rule of both scenes.
std::vector<std::string> scene_overrides(const CalibrationConfig& c);
DemForward make_forward(const CalibrationConfig& c);
// The resolved problem (targets, space, constraint, base configurations) that the journal's
// fingerprint hashes; method and budget are not part of it, so a resume may change them.
std::string problem_text(const CalibrationConfig& c, const DemForward& forward);

// One line of progress (stderr in the CLI).
using CalibrationLog = std::function<void(const std::string&)>;

struct CalibrationOutcome {
  FitResult fit;  // best point, residuals, strengths, sensitivity (Jacobian, sigma)
  bool identifiable = true;
  bool feasible = false;  // every relative error within rel_tolerance
  bool reachable = true;  // false: no point in the bounds reaches the targets
  Verdict status = Verdict::Failed;
  std::string reason;             // a sentence for people
  std::optional<ShapeStep> step;  // status discontinuous: the step that straddles the target
  Method method = Method::Scaling;
  StartRule start = StartRule::Scaling;
  Point first_guess;                  // where the start phase began
  int start_evaluations = 0;          // forward points run by the start phase
  int search_evaluations = 0;         // by the optimiser (start phase excluded)
  int sensitivity_evaluations = 0;    // by the sensitivity stencil
  int evaluations = 0;                // start + search (what reaching the fit cost)
  int reused = 0;                     // journal rows reused from an earlier run
  int evaluations_to_tolerance = -1;  // distinct points until the first one within tolerance
  double wall_to_tolerance = kNaN;    // [s] of this invocation until then (reused: 0)
  double wall_s = 0;                  // [s] start + search
  double total_wall_s = 0;            // [s] sensitivity included
  std::vector<std::string> run_overrides;
  std::vector<Evaluation> history;  // every point visited, in index order
};

// The verdict's sentence for a fit within tolerance: which targets it covers, with their
// errors, and (two strength targets, no ratio target) the error of the ratio they imply,
// which is not covered.
std::string converged_reason(const Targets& t, const Strengths& s, double tol);

// Solves the problem. The start phase: "scaling" runs start_evaluations iterations of the
// scaling method (the whole method when method = "scaling"), "paper" takes Eqs. 12-14 without
// a run, "initial" the [parameters] initial values. The optimiser then starts from the best
// point so far, sharing the cache. journal (may be null) is resumed and appended to. executor:
// where the forward runs go (empty: threads of this process, c.threads points at once in a
// batch; cal::farm_executor: MPI ranks); the outcome is the same either way, wall times aside.
CalibrationOutcome run_calibration(const CalibrationConfig& c, const DemForward& forward,
                                   JournalFile* journal, const CalibrationLog& log = {},
                                   const BatchExecutor& executor = {});
// The same on any forward model f (the scenes of c unused): run_overrides stays empty. f is taken
// to honour the scaling law as the DEM does (docs/model.md 9): the scaling method and the
// sensitivity's sigma_n^b column (choose_stencil) rely on it.
CalibrationOutcome run_calibration(const CalibrationConfig& c, const Forward& f,
                                   JournalFile* journal, const CalibrationLog& log = {},
                                   const BatchExecutor& executor = {});

}  // namespace cal
