#include "calibrate/workflow/calibration_result.h"

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <type_traits>

#include "calibrate/dem/ensemble.h"
#include "calibrate/problem/report_text.h"
#include "calibrate/workflow/calibration_text.h"
#include "io/schema.h"

namespace cal {

namespace {

std::string json_matrix(const Eigen::MatrixXd& m) {
  std::string s = "[";
  for (int i = 0; i < m.rows(); ++i) {
    s += i ? ", [" : "[";
    for (int j = 0; j < m.cols(); ++j) s += (j ? ", " : "") + io::Json::number(m(i, j));
    s += "]";
  }
  return s + "]";
}

io::Json params_json(const Point& p) {
  io::Json j;
  j.add("sigma_n_MPa", p.sigma_n_MPa)
      .add("sigma_s_MPa", p.sigma_s_MPa)
      .add("alpha", p.alpha())
      .add("mu_b", p.mu_b);
  return j;
}

io::Json achieved_json(const Strengths& s) {
  io::Json j;
  j.add("sigma_c_MPa", s.sigma_c_MPa)
      .add("sigma_f_MPa", s.sigma_f_MPa)
      .add("ratio", s.sigma_c_MPa / s.sigma_f_MPa);
  // Run only for a sigma_confined target: a two-target document keeps its keys.
  if (std::isfinite(s.sigma_confined_MPa)) j.add("sigma_confined_MPa", s.sigma_confined_MPa);
  add_ensemble_keys(j, s);  // the ensemble's standard errors and scatter (realizations > 1)
  return j;
}

// The forward validation of the fit: fresh runs at perturbed time-step fractions etc.
ValidationReport validate_fit(const CalibrationConfig& c, const DemForward& forward,
                              const Targets& targets, const FitResult& fit,
                              const CalibrationLog& log) {
  ValidationOptions vo = validation_options(c);
  // An ensemble's time-step error is inside its seed-to-seed scatter; fresh seeds judge it.
  if (c.realizations > 1) vo.dt_fractions.clear();
  const auto cases = validation_cases(vo, forward, fit.point);
  if (log) log("validating: " + std::to_string(cases.size()) + " fresh forward pairs");
  return run_validation(
      forward, fit.point, targets, cases,
      [&](const ValidationRow& row, int done, int total) {
        if (log)
          log("validate " + std::to_string(done) + "/" + std::to_string(total) + " " + row.c.label +
              ": sigma_c " + shown(100 * row.err_c, "%+.2f") + " %, sigma_f " +
              shown(100 * row.err_f, "%+.2f") + " %" +
              (row.confined ? ", sigma_confined " + shown(100 * row.err_confined, "%+.2f") + " %"
                            : std::string()));
      },
      baseline_row(fit.strengths, targets));
}

void log_problem(const CalibrationConfig& c, const Targets& targets, const CalibrationLog& log) {
  if (!log) return;
  log("targets " + targets_text(c, targets) + ", constraint " + constraint_text(c) + ", method " +
      to_string(c.method) +
      (c.method == Method::Scaling ? "" : " (start: " + to_string(c.start) + ")") + ", budget " +
      std::to_string(c.max_evaluations) + " points, tolerance " +
      shown(100 * c.rel_tolerance, "%.3g") + " %");
}

bool fitted(const CalibrationResult& r) {
  return !r.outcome.fit.parameters.empty();
}
bool has_jacobian(const CalibrationResult& r) {
  return r.outcome.fit.jacobian.size() > 0;
}

// The achieved strengths, with the sample modulus when it was a target.
io::Json achieved_doc(const CalibrationResult& res) {
  io::Json achieved = achieved_json(res.outcome.fit.strengths);
  if (res.modulus) achieved.add("modulus_GPa", res.modulus->sample_modulus_GPa);
  return achieved;
}

io::Json errors_doc(const CalibrationResult& res) {
  io::Json errors;
  for (const auto& [key, value] : relative_errors(res)) errors.add(key, value);
  return errors;
}

io::Json targets_json(const CalibrationResult& res) {
  const CalibrationConfig& c = res.config;
  io::Json t;
  if (!c.dataset.empty()) t.add("dataset", c.dataset);
  if (res.targets.sigma_c_MPa) t.add("sigma_c_MPa", *res.targets.sigma_c_MPa);
  if (res.targets.sigma_f_MPa) t.add("sigma_f_MPa", *res.targets.sigma_f_MPa);
  if (res.targets.ratio) t.add("ratio", *res.targets.ratio);
  if (res.targets.sigma_confined_MPa) t.add("sigma_confined_MPa", *res.targets.sigma_confined_MPa);
  if (res.modulus) t.add("modulus_GPa", res.modulus->target_GPa);
  return t;
}

io::Json constraint_json(const CalibrationConfig& c) {
  io::Json k;
  k.add("fix", to_string(c.fix));
  if (c.fix != Fix::None) k.add("value", c.fix_value);
  return k;
}

// The cascade step that straddles the target (status discontinuous).
io::Json step_json(const ShapeStep& step) {
  io::Json st;
  st.add("parameter", to_string(step.parameter))
      .add("quantity", to_string(step.quantity))
      .add("target", step.target)
      .add("below", io::Json()
                        .add(to_string(step.parameter), step.below_t)
                        .add("value", step.below_value)
                        .add("sigma_n_MPa", step.below_sigma_n))
      .add("above", io::Json()
                        .add(to_string(step.parameter), step.above_t)
                        .add("value", step.above_value)
                        .add("sigma_n_MPa", step.above_sigma_n));
  return st;
}

io::Json sensitivity_json(const FitResult& fit) {
  io::Json s;
  s.add("free", fit.free_names)
      .add("residuals", fit.residual_names)
      .raw("jacobian_unit", json_matrix(fit.jacobian))
      .raw("jacobian_physical", json_matrix(fit.jacobian_physical))
      .add("singular_values",
           std::vector<double>(fit.singular_values.data(),
                               fit.singular_values.data() + fit.singular_values.size()))
      .add("condition_number", fit.condition_number);
  return s;
}

io::Json uncertainty_json(const FitResult& fit, double scatter) {
  io::Json u, sig;
  for (size_t i = 0; i < fit.free_names.size() && i < fit.parameter_sigma.size(); ++i)
    sig.add(fit.free_names[i], fit.parameter_sigma[i]);
  u.add("scatter", scatter).add("parameter_sigma", sig);
  return u;
}

// The JSON form of a section of the result document (an unfitted result's parameters,
// achieved and relative_error are empty objects).
std::string section_json(CalibrationSection s, const CalibrationResult& res) {
  using S = CalibrationSection;
  const FitResult& fit = res.outcome.fit;
  const bool empty = !fitted(res);
  switch (s) {
    case S::Targets:
      return targets_json(res).str();
    case S::Constraint:
      return constraint_json(res.config).str();
    case S::Parameters:
      return empty ? "{}" : params_json(fit.point).str();
    case S::Achieved:
      return empty ? "{}" : achieved_doc(res).str();
    case S::RelativeError:
      return empty ? "{}" : errors_doc(res).str();
    case S::Step:
      return step_json(*res.outcome.step).str();
    case S::NearestReachable:
      return io::Json()
          .add("parameters", params_json(fit.point))
          .add("achieved", achieved_json(fit.strengths))
          .str();
    case S::FirstGuess:
      return params_json(res.outcome.first_guess).str();
    case S::ModulusFit:
      return modulus_json(*res.modulus).str();
    case S::Sensitivity:
      return sensitivity_json(fit).str();
    case S::Uncertainty:
      return uncertainty_json(fit, res.config.scatter).str();
    case S::Packings:
      return packing_cache_json().str();
    case S::Validation:
      return validation_json(*res.validation).str();
    case S::FreshSeeds:
      return fresh_seed_json(*res.fresh_seeds).str();
    case S::Posterior:
      return posterior_json(*res.posterior).str();
    case S::Value:
    case S::History:
    case S::ResultToml:
      break;
  }
  throw std::logic_error("the result JSON has no section for this key");
}

std::vector<double> row_major(const Eigen::MatrixXd& m) {
  std::vector<double> v;
  for (int i = 0; i < m.rows(); ++i)
    for (int k = 0; k < m.cols(); ++k) v.push_back(m(i, k));
  return v;
}

using Res = CalibrationResult;
using Sec = CalibrationSection;

// A member of the outcome as a plain value (counts widened as the JSON writes them).
template <auto M>
CalibrationValue outcome_value(const Res& r) {
  if constexpr (std::is_same_v<std::remove_cvref_t<decltype(r.outcome.*M)>, int>)
    return static_cast<long long>(r.outcome.*M);
  else
    return r.outcome.*M;
}
constexpr unsigned kEveryFormat = kCalJson | kCalPython | kCalRecord;

// clang-format off
// One row per top-level key; the JSON's key order is this order, and Python's (its own keys
// last).
const CalibrationField kFields[] = {
  {.key = "feasible", .type = "bool", .formats = kEveryFormat,
   .get = outcome_value<&CalibrationOutcome::feasible>,
   .doc = "every relative error within the tolerance",
   .text = {.label = "feasible"}},
  {.key = "status", .type = "text", .formats = kEveryFormat,
   .get = [](const Res& r) -> CalibrationValue { return to_string(r.outcome.status); },
   .doc = "the verdict: \"converged\", or why the search stopped short (\"unreachable\", ...)",
   .text = {.label = "status", .joins = true}},
  {.key = "reason", .type = "text",
   .get = outcome_value<&CalibrationOutcome::reason>,
   .doc = "the verdict in a sentence for people",
   .text = {.label = "reason"}},
  {.key = "converged", .type = "bool",
   .get = [](const Res& r) -> CalibrationValue { return r.outcome.fit.converged; },
   .doc = "the optimiser stopped on its tolerance",
   .text = {.label = "converged"}},
  {.key = "reachable", .type = "bool",
   .get = outcome_value<&CalibrationOutcome::reachable>,
   .doc = "some point in the bounds reaches the targets",
   .text = {.label = "reachable", .joins = true}},
  {.key = "identifiable", .type = "bool",
   .get = outcome_value<&CalibrationOutcome::identifiable>,
   .doc = "the targets can fix every free parameter",
   .text = {.label = "identifiable", .joins = true}},
  {.key = "targets", .section = Sec::Targets, .type = "object", .unit = "MPa, GPa",
   .doc = "dataset, sigma_c_MPa, sigma_f_MPa, ratio, sigma_confined_MPa, modulus_GPa: those given",
   .text = {.label = "calibration of", .title = true, .value = text::targets}},
  {.key = "constraint", .section = Sec::Constraint, .type = "object",
   .doc = "fix (\"alpha\", \"mu_b\", \"none\") and its value",
   .text = {.label = "constraint", .title = true, .value = text::constraint}},
  {.key = "method", .type = "text", .formats = kEveryFormat,
   .get = [](const Res& r) -> CalibrationValue { return to_string(r.config.method); },
   .doc = "the search method",
   .text = {.label = "method", .title = true}},
  {.key = "start", .type = "text",
   .get = [](const Res& r) -> CalibrationValue {
     return r.config.method == Method::Scaling ? std::string("paper+scaling")
                                               : to_string(r.config.start);
   },
   .doc = "where the search began",
   .text = {.label = "start"}},
  {.key = "start_table", .type = "bool",
   .get = [](const Res& r) -> CalibrationValue { return r.config.table_start != nullptr; },
   .doc = "the start was a response table's answer for the targets (--table)",
   .text = {.label = "from a table", .joins = true}},
  {.key = "free", .type = "list of text",
   .get = [](const Res& r) -> CalibrationValue { return r.outcome.fit.free_names; },
   .doc = "the free parameters",
   .text = {.label = "free"}},
  {.key = "parameters", .section = Sec::Parameters, .type = "object", .unit = "MPa",
   .doc = "the fit: sigma_n_MPa, sigma_s_MPa, alpha, mu_b (empty without a fit)",
   .text = {.label = "parameters", .lines = text::parameters}},
  {.key = "achieved", .section = Sec::Achieved, .type = "object", .unit = "MPa, GPa",
   .doc = "its strengths sigma_c_MPa, sigma_f_MPa, their ratio, sigma_confined_MPa for that target (an ensemble: their standard errors)",
   .text = {.label = "achieved", .lines = text::achieved}},
  {.key = "relative_error", .section = Sec::RelativeError, .type = "object",
   .doc = "achieved / target - 1 of each target, and of the ratio two strengths imply",
   .text = {.label = "relative error", .value = text::relative_error}},
  {.key = "step", .section = Sec::Step, .type = "object",
   .present = [](const Res& r) { return fitted(r) && r.outcome.step.has_value(); },
   .when = "status discontinuous", .doc = "the cascade step that straddles the target",
   .text = {.label = "step", .value = text::step}},
  // Not in the text: it is the fit's own parameters and strengths, shown above it.
  {.key = "nearest_reachable", .section = Sec::NearestReachable, .type = "object",
   .present = [](const Res& r) { return fitted(r) && !r.outcome.feasible; },
   .when = "not feasible", .doc = "the best point's parameters and strengths"},
  {.key = "evaluations", .type = "integer",
   .get = outcome_value<&CalibrationOutcome::evaluations>,
   .doc = "forward pairs the fit cost (start + search)",
   .text = {.label = "evaluations"}},
  {.key = "start_evaluations", .type = "integer",
   .get = outcome_value<&CalibrationOutcome::start_evaluations>,
   .doc = "of those, by the start phase",
   .text = {.label = "start", .joins = true}},
  {.key = "search_evaluations", .type = "integer",
   .get = outcome_value<&CalibrationOutcome::search_evaluations>,
   .doc = "of those, by the optimiser",
   .text = {.label = "search", .joins = true}},
  {.key = "sensitivity_evaluations", .type = "integer",
   .get = outcome_value<&CalibrationOutcome::sensitivity_evaluations>,
   .doc = "forward pairs of the sensitivity stencil",
   .text = {.label = "sensitivity", .joins = true}},
  {.key = "reused_evaluations", .type = "integer",
   .get = outcome_value<&CalibrationOutcome::reused>,
   .doc = "journal rows reused from an earlier run",
   .text = {.label = "reused", .joins = true}},
  {.key = "evaluations_to_tolerance", .type = "integer",
   .get = outcome_value<&CalibrationOutcome::evaluations_to_tolerance>,
   .doc = "distinct points until the first within tolerance, -1 if none",
   .text = {.label = "first within tolerance", .joins = true}},
  {.key = "wall_s", .type = "number", .unit = "s",
   .get = outcome_value<&CalibrationOutcome::wall_s>,
   .doc = "wall time of start and search",
   .text = {.label = "wall time", .format = "%.1f"}},
  {.key = "wall_to_tolerance_s", .type = "number", .unit = "s",
   .get = outcome_value<&CalibrationOutcome::wall_to_tolerance>,
   .doc = "wall time until the first point within tolerance (null if none)",
   .text = {.label = "to tolerance", .joins = true, .format = "%.1f"}},
  {.key = "total_wall_s", .type = "number", .unit = "s",
   .get = outcome_value<&CalibrationOutcome::total_wall_s>,
   .doc = "wall time with the sensitivity",
   .text = {.label = "with the sensitivity", .joins = true, .format = "%.1f"}},
  {.key = "first_guess", .section = Sec::FirstGuess, .type = "object", .unit = "MPa",
   .doc = "the point the start phase began from",
   .text = {.label = "first guess", .value = text::first_guess}},
  {.key = "modulus_fit", .section = Sec::ModulusFit, .type = "object",
   .present = [](const Res& r) { return r.modulus.has_value(); }, .when = "a modulus target",
   .doc = "the particle modulus fitted first",
   .text = {.label = "modulus fit", .lines = text::modulus_fit}},
  {.key = "sensitivity", .section = Sec::Sensitivity, .type = "object",
   .present = has_jacobian, .when = "a Jacobian",
   .doc = "free, residuals, jacobian_unit, jacobian_physical, singular_values, condition_number",
   .text = {.label = "sensitivity", .lines = text::sensitivity}},
  {.key = "sensitivity_stencil", .type = "text", .present = has_jacobian,
   .get = [](const Res& r) -> CalibrationValue { return to_string(r.outcome.fit.stencil); },
   .when = "a Jacobian",
   .doc = "how the Jacobian was measured: \"central\" (2 points per free parameter) or "
          "\"scaling_law\" (the sigma_n^b column from the scaling law, docs/model.md 9; the shape "
          "parameter by central differences)",
   .text = {.label = "stencil"}},
  {.key = "uncertainty", .section = Sec::Uncertainty, .type = "object",
   .present = has_jacobian, .when = "a Jacobian",
   .doc = "the targets' scatter and the parameter_sigma it implies",
   .text = {.label = "uncertainty", .value = text::uncertainty}},
  {.key = "identifiability", .type = "text",
   .get = [](const Res& r) -> CalibrationValue { return r.outcome.fit.identifiability; },
   .doc = "the free parameters against the independent targets, in words",
   .text = {.label = "identifiability"}},
  {.key = "run_overrides", .type = "list of text",
   .get = outcome_value<&CalibrationOutcome::run_overrides>,
   .doc = "the `icedem run --set` keys that reproduce the fit",
   .text = {.label = "reproduce", .lines = text::reproduce}},
  {.key = "replica_dt_fractions", .type = "list of numbers",
   .present = [](const Res& r) { return !r.config.replica_dt_fractions.empty(); },
   .get = [](const Res& r) -> CalibrationValue { return r.config.replica_dt_fractions; },
   .when = "replicas", .doc = "each point is the mean over run.dt_fraction = these",
   .text = {.label = "mean over dt_fraction", .format = nullptr}},
  // These two are not in the text: they are in the reproduce lines.
  {.key = "compression_config", .type = "text", .dem_only = true,
   .get = [](const Res& r) -> CalibrationValue { return compression_path(r.config); },
   .when = "always (Python: not with forward=)", .doc = "the compression run file"},
  {.key = "bending_config", .type = "text", .dem_only = true,
   .get = [](const Res& r) -> CalibrationValue { return bending_path(r.config); },
   .when = "always (Python: not with forward=)", .doc = "the bending run file"},
  {.key = "realizations", .type = "integer",
   .present = [](const Res& r) { return r.config.realizations > 1; },
   .get = [](const Res& r) -> CalibrationValue { return static_cast<long long>(r.config.realizations); },
   .when = "an ensemble", .doc = "samples per point",
   .text = {.label = "realizations"}},
  {.key = "packings", .section = Sec::Packings, .type = "object",
   .present = [](const Res& r) { return r.config.realizations > 1; }, .when = "an ensemble",
   .doc = "the packing cache's use",
   .text = {.label = "packings", .lines = text::packings}},
  {.key = "validation", .section = Sec::Validation, .type = "object",
   .present = [](const Res& r) { return r.validation.has_value(); }, .when = "--validate",
   .doc = "the fit's forward validation on fresh runs",
   .text = {.label = "validation", .lines = text::validation}},
  {.key = "fresh_seeds", .section = Sec::FreshSeeds, .type = "object",
   .present = [](const Res& r) { return r.fresh_seeds.has_value(); },
   .when = "--validate, an ensemble", .doc = "the fit on as many fresh seeds",
   .text = {.label = "fresh seeds", .lines = text::fresh_seeds}},
  {.key = "posterior", .section = Sec::Posterior, .type = "object",
   .present = [](const Res& r) { return r.posterior.has_value(); }, .when = "--posterior",
   .doc = "the posterior over the free parameters",
   .text = {.label = "posterior", .lines = text::posterior}},
  {.key = "out", .type = "text",
   .present = [](const Res& r) { return !r.out.empty(); },
   .get = [](const Res& r) -> CalibrationValue { return r.out; }, .when = "a journal",
   .doc = "the journal and result file",
   .text = {.label = "result"}},
  // These three are not in the text (nor in the JSON): Python's.
  {.key = "history", .section = Sec::History, .type = "object", .formats = kCalPython,
   .doc = "every point visited, as NumPy columns"},
  {.key = "result_toml", .section = Sec::ResultToml, .type = "text", .formats = kCalPython,
   .doc = "the calibration file with [fitted] (empty without a fit)"},
  {.key = "report", .type = "text", .formats = kCalPython,
   .doc = "the text `icedem calibrate` prints (result_report)"},
};
// clang-format on

}  // namespace

ValidationOptions validation_options(const CalibrationConfig& c) {
  ValidationOptions vo;
  vo.dt_fractions = c.dt_fractions;
  vo.speed_factors = c.speed_factors;
  vo.diameter_factors = c.diameter_factors;
  vo.seeds = c.seeds;
  vo.position_jitter = c.position_jitter;
  return vo;
}

std::string targets_text(const CalibrationConfig& c, const Targets& targets) {
  std::string text;
  if (!c.dataset.empty()) text = c.dataset + " ";
  text +=
      "(" +
      std::string(targets.sigma_c_MPa ? "sigma_c " + shown(*targets.sigma_c_MPa) + " MPa" : "") +
      (targets.sigma_c_MPa && targets.sigma_f_MPa ? ", " : "") +
      (targets.sigma_f_MPa ? "sigma_f " + shown(*targets.sigma_f_MPa) + " MPa" : "") +
      (targets.ratio ? std::string(targets.sigma_c_MPa || targets.sigma_f_MPa ? ", " : "") +
                           "ratio " + shown(*targets.ratio)
                     : "") +
      ")";
  return text;
}

std::string constraint_text(const CalibrationConfig& c) {
  return c.fix == Fix::None ? "none" : to_string(c.fix) + " = " + shown(c.fix_value);
}

CalibrationResult calibrate(const CalibrationConfig& given, const DemForward& forward,
                            JournalFile* journal, bool validate, const CalibrationLog& log,
                            const BatchExecutor& executor) {
  CalibrationConfig c = given;
  resolve_constraint(c, forward);
  CalibrationResult r{c, make_targets(c), {}, {}, {}, journal ? journal->path() : "", {}, {}};
  log_problem(c, r.targets, log);
  r.outcome = run_calibration(c, forward, journal, log, executor);
  const FitResult& fit = r.outcome.fit;
  if (log && c.realizations > 1) log(packing_cache_text());
  if (const std::string w = noise_warning(fit.strengths, r.targets); log && !w.empty()) log(w);
  if (validate && fit.strengths.ok && !fit.parameters.empty()) {
    if (c.realizations > 1) {
      // Seeds seed + N ... seed + 2N - 1: none of the fit's own samples recurs.
      if (log) log("validating: " + std::to_string(c.realizations) + " fresh seeds");
      r.fresh_seeds =
          fresh_seed_check(forward, fit.point, r.targets, c.realizations, c.realizations,
                           kFreshSeedTolerance, {}, fit_sems(fit.strengths));
    }
    r.validation = validate_fit(c, forward, r.targets, fit, log);
  }
  return r;
}

CalibrationResult calibrate(const CalibrationConfig& given, const Forward& f, JournalFile* journal,
                            const CalibrationLog& log, const BatchExecutor& executor) {
  CalibrationConfig c = given;
  resolve_constraint(c, false);  // a user's forward has no packing: the lattice default
  CalibrationResult r{c, make_targets(c), {}, {}, {}, journal ? journal->path() : "", {}, {}};
  log_problem(c, r.targets, log);
  r.outcome = run_calibration(c, f, journal, log, executor);
  return r;
}

std::span<const CalibrationField> result_fields() {
  return kFields;
}

std::string result_fields_reference() {
  std::string out = "| key | type | unit | when | in | meaning |\n|---|---|---|---|---|---|\n";
  const auto cell = [](std::string_view v) {
    return v.empty() ? std::string("-") : std::string(v);
  };
  for (const CalibrationField& f : kFields) {
    std::string in;
    for (auto [bit, name] : {std::pair{kCalJson, "json"}, std::pair{kCalPython, "python"},
                             std::pair{kCalRecord, "/result attribute"}})
      if (f.carried_by(bit)) in += (in.empty() ? "" : ", ") + std::string(name);
    if (!f.text.label.empty()) in += (in.empty() ? "" : ", ") + std::string("report");
    out += "| `" + std::string(f.key) + "` | " + std::string(f.type) + " | " + cell(f.unit) +
           " | " + (f.when.empty() ? std::string("always") : std::string(f.when)) + " | " + in +
           " | " + io::markdown_cell(std::string(f.doc)) + " |\n";
  }
  return out;
}

io::Json result_json(const CalibrationResult& res) {
  io::Json j;
  for (const CalibrationField& f : result_fields()) {
    if (!f.carried_by(kCalJson) || !f.there(res)) continue;
    if (f.section != CalibrationSection::Value) {
      j.raw(f.key, section_json(f.section, res));
      continue;
    }
    std::visit([&](const auto& v) { j.add(f.key, v); }, f.get(res));
  }
  return j;
}

std::map<std::string, std::string> record_attributes(const CalibrationResult& res) {
  std::map<std::string, std::string> a;
  for (const CalibrationField& f : result_fields()) {
    if (!f.carried_by(kCalRecord)) continue;
    const CalibrationValue v = f.get(res);
    if (const bool* b = std::get_if<bool>(&v))
      a[std::string(f.key)] = *b ? "true" : "false";
    else
      a[std::string(f.key)] = std::get<std::string>(v);
  }
  return a;
}

std::string result_toml(const CalibrationResult& r) {
  CalibrationConfig c = r.config;
  const Point& p = r.outcome.fit.point;
  c.compression = std::filesystem::absolute(compression_path(c)).string();
  c.bending = std::filesystem::absolute(bending_path(c)).string();
  c.fitted_sigma_n = p.sigma_n_MPa;
  c.fitted_alpha = p.alpha();
  c.fitted_mu_b = p.mu_b;
  const FitSems sem = fit_sems(r.outcome.fit.strengths);
  c.fitted_sem_c = sem.sigma_c, c.fitted_sem_f = sem.sigma_f;
  c.fitted_sem_confined = sem.sigma_confined;
  return "# Written by icedem calibrate: the problem, and the fitted parameters in [fitted].\n"
         "# icedem validate reads it (from the result file or saved as a .toml).\n\n" +
         to_toml(c);
}

namespace {

// One array of /result: its name, when it is there, its values (row major) with their shape, and
// what it holds. The posterior's arrays are the posterior's own (add_posterior_arrays).
struct ResultArray {
  std::string_view name;
  bool (*present)(const CalibrationResult&);
  ResultRecord::Array (*get)(const CalibrationResult&);
  std::string_view doc;
};

ResultRecord::Array matrix_array(const Eigen::MatrixXd& m) {
  return {row_major(m),
          {static_cast<unsigned long long>(m.rows()), static_cast<unsigned long long>(m.cols())}};
}

const ResultArray kArrays[] = {
    {"point", fitted,
     [](const Res& r) -> ResultRecord::Array {
       const Point& p = r.outcome.fit.point;
       return {{p.sigma_n_MPa, p.sigma_s_MPa, p.mu_b}, {}};
     },
     "the fit: sigma_n^b, sigma_s^b [MPa], mu_b"},
    {"residuals", fitted,
     [](const Res& r) -> ResultRecord::Array {
       return {r.outcome.fit.residuals, {}};
     },
     "its weighted relative residuals, in the order of sensitivity.residuals"},
    {"jacobian_unit", has_jacobian,
     [](const Res& r) { return matrix_array(r.outcome.fit.jacobian); },
     "d residual / d unit coordinate (rows: residuals, columns: free parameters)"},
    {"jacobian_physical", has_jacobian,
     [](const Res& r) { return matrix_array(r.outcome.fit.jacobian_physical); },
     "d residual / d parameter in its own unit"},
    {"parameter_sigma", has_jacobian,
     [](const Res& r) -> ResultRecord::Array {
       return {r.outcome.fit.parameter_sigma, {}};
     },
     "the Gauss-Newton 1-sigma of each free parameter at the targets' scatter"},
};

}  // namespace

std::string result_arrays_reference() {
  std::string out = "| array | when | holds |\n|---|---|---|\n";
  out +=
      "| `/result` attributes, `result_json`, `result_toml`, `identifiability` | always | the "
      "keys marked above, the document, the calibration file with [fitted], the report |\n";
  for (const ResultArray& a : kArrays)
    out += "| `" + std::string(a.name) + "` | " + (a.present == fitted ? "a fit" : "a Jacobian") +
           " | " + io::markdown_cell(std::string(a.doc)) + " |\n";
  out +=
      "| `posterior_samples`, `posterior_unit`, `posterior_weights`, `predictive_points`, "
      "`predictive_strengths` | --posterior | the posterior's draws and predictive check "
      "(docs/calibration.md 8) |\n";
  return out;
}

ResultRecord result_record(const CalibrationResult& res) {
  ResultRecord rec;
  rec.attributes = record_attributes(res);
  rec.texts = {{"result_json", result_json(res).str()},
               {"result_toml", result_toml(res)},
               {"identifiability", res.outcome.fit.identifiability}};
  for (const ResultArray& a : kArrays)
    if (a.present(res)) rec.arrays[std::string(a.name)] = a.get(res);
  if (res.posterior) add_posterior_arrays(*res.posterior, rec);
  return rec;
}

void write_result(JournalFile& journal, const CalibrationResult& r) {
  journal.finish(result_record(r));
}

std::vector<std::pair<std::string, double>> relative_errors(const CalibrationResult& res) {
  const Targets& t = res.targets;
  const Strengths& s = res.outcome.fit.strengths;
  std::vector<std::pair<std::string, double>> e;
  if (t.sigma_c_MPa) e.emplace_back("sigma_c", s.sigma_c_MPa / *t.sigma_c_MPa - 1);
  if (t.sigma_f_MPa) e.emplace_back("sigma_f", s.sigma_f_MPa / *t.sigma_f_MPa - 1);
  const double tr = t.ratio                            ? *t.ratio
                    : (t.sigma_c_MPa && t.sigma_f_MPa) ? *t.sigma_c_MPa / *t.sigma_f_MPa
                                                       : kNaN;
  if (std::isfinite(tr)) e.emplace_back("ratio", s.sigma_c_MPa / s.sigma_f_MPa / tr - 1);
  if (t.sigma_confined_MPa)
    e.emplace_back("sigma_confined", s.sigma_confined_MPa / *t.sigma_confined_MPa - 1);
  if (res.modulus)
    e.emplace_back("modulus", res.modulus->sample_modulus_GPa / res.modulus->target_GPa - 1);
  return e;
}

}  // namespace cal
