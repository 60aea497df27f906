// Forward validation of a fitted parameter set: fresh runs of both tests (and, for a three-target
// fit, the confined prism) at the fitted point,
// perturbed the ways docs/model.md 5.4 says a perfect lattice must be judged (time-step fractions,
// seeded imperfections) and the ways a user may ask about transfer (other particle sizes,
// loading speeds), with each run's error against the targets and the mean and spread over the
// perturbed runs: the error a user can expect from the fit, not the optimiser's best point.
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/dem/ensemble.h"
#include "calibrate/problem/objective.h"
#include "io/json.h"

namespace cal {

// What a case varies: nothing (the fit's own runs) or one setting. Rows of a group are
// summarised together; the name is the JSON's and the table's.
enum class CaseGroup { Fit, DtFraction, Speed, Diameter, Seed };
inline constexpr std::array<std::string_view, 5> kCaseGroupNames{"fit", "dt_fraction", "speed",
                                                                 "diameter", "seed"};
std::string to_string(CaseGroup g);

// One variant: a label, the typed edit of each scene's run after the point, and the same edits
// as `icedem run --set` strings (for the report; both scenes' in one list).
struct ValidationCase {
  std::string label;  // e.g. "dt_fraction 0.7"
  CaseGroup group = CaseGroup::Fit;
  std::vector<std::string> overrides;
  SceneEdit compression, bending;
};
// A case from its label, group and the edits of both scenes (overrides printed from them).
ValidationCase validation_case(std::string label, CaseGroup group, const SceneEdit& compression,
                               const SceneEdit& bending);

struct ValidationOptions {
  std::vector<double> dt_fractions = {0.7, 0.75, 0.85};  // run.dt_fraction values
  std::vector<double> speed_factors;                     // loading and approach speeds times these
  std::vector<double> diameter_factors;  // both scenes' particle diameters times these
  int seeds = 0;                         // seeded repeats (imperfections.seed = 1..seeds)
  // Their imperfections.position_jitter. Small against the bond failure elongation
  // (sigma_n^b / E ~ 7e-4 of D at Table 1): it scatters the cascade, not the seating.
  // (0.005 D lowers sigma_c by 22 % at D = 20 mm: the plates then load one sphere at a time.)
  double position_jitter = 0.0005;
};

// The cases for options at point p on the forward's bases (speeds and diameters are read from
// the base configurations). A dt fraction equal to the base's is skipped (that is the fit).
std::vector<ValidationCase> validation_cases(const ValidationOptions& o, const DemForward& base,
                                             const Point& p);

struct ValidationRow {
  ValidationCase c;
  SceneRun compression, bending;
  // The confined prism, when the forward has it (a sigma_confined target); it takes the
  // compression edit (it is a compression sample).
  std::optional<SceneRun> confined;
  double err_c = kNaN, err_f = kNaN, err_ratio = kNaN;  // relative errors against the targets
  double err_confined = kNaN;
  bool ok = false;  // every run Ok
};

struct GroupSummary {
  std::string group;  // a CaseGroup's name, or "scatter" (the scatter-type rows together)
  int n = 0;          // ok rows
  double mean_c = kNaN, mean_f = kNaN, mean_ratio = kNaN;  // mean relative error
  double sd_c = kNaN, sd_f = kNaN;  // sample standard deviation of the errors
  double max_abs_c = kNaN, max_abs_f = kNaN;
  // The confined prism's errors (NaN without it).
  double mean_confined = kNaN, sd_confined = kNaN, max_abs_confined = kNaN;
};

struct ValidationReport {
  Point point;
  std::vector<ValidationRow> rows;
  std::vector<GroupSummary> groups;
  int failed = 0;
  double wall_s = 0;
};

using ValidationLog = std::function<void(const ValidationRow&, int done, int total)>;

// Runs every case (one compression and one bending run each, and the confined prism when base
// has it, side by side on two threads). targets may lack
// a strength; its errors stay NaN. A baseline row (the fit's own runs, group "fit") may be
// given from the calibration: it is listed first and not rerun. The runs go through runner when
// given (a journal of finished runs: see SceneRunner), else base.run_scene.
ValidationReport run_validation(const DemForward& base, const Point& p, const Targets& targets,
                                const std::vector<ValidationCase>& cases,
                                const ValidationLog& log = {},
                                const std::optional<ValidationRow>& baseline = std::nullopt,
                                const SceneRunner& runner = {});

// The baseline row of a calibration's best point (strengths already measured).
ValidationRow baseline_row(const Strengths& s, const Targets& targets);

// Errors of strengths against targets: relative (achieved / target - 1), NaN where missing.
void fill_errors(ValidationRow& row, const Targets& targets);

// The report as JSON: rows (label, group, overrides, strengths, errors, status) and groups; with
// the confined prism, rows add sigma_confined_MPa, err_sigma_confined and confined_status, and
// groups mean_, sd_ and max_abs_err_sigma_confined.
io::Json validation_json(const ValidationReport& r);

// A fixed-width table for people.
std::string validation_table(const ValidationReport& r, const Targets& targets);

// The document of `icedem validate`: the point judged, against what, on which runs, the report
// and (with an ensemble) the fresh-seed check.
struct ValidationResult {
  Point point;
  Targets targets;
  std::vector<std::string> run_overrides;  // the point's overrides of both run files
  std::string compression_config, bending_config;
  ValidationReport report;
  std::optional<FreshSeedCheck> fresh;
};

// As JSON: parameters, targets, run_overrides, compression_config, bending_config, validation
// and fresh_seeds (with an ensemble).
io::Json validate_result_json(const ValidationResult& r);

// As text for people: a heading naming source (the parameter file), the fresh-seed check, the
// table and the wall time.
std::string validate_result_text(const ValidationResult& r, const std::string& source);

}  // namespace cal
