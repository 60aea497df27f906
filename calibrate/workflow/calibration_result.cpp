#include "calibrate/workflow/calibration_result.h"

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <type_traits>

#include "calibrate/dem/ensemble.h"
#include "calibrate/problem/report_text.h"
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

// Relative errors per target, and of the ratio the two strength targets imply.
io::Json errors_json(const Targets& t, const Strengths& s) {
  io::Json j;
  if (t.sigma_c_MPa) j.add("sigma_c", s.sigma_c_MPa / *t.sigma_c_MPa - 1);
  if (t.sigma_f_MPa) j.add("sigma_f", s.sigma_f_MPa / *t.sigma_f_MPa - 1);
  const double tr = t.ratio                            ? *t.ratio
                    : (t.sigma_c_MPa && t.sigma_f_MPa) ? *t.sigma_c_MPa / *t.sigma_f_MPa
                                                       : kNaN;
  if (std::isfinite(tr)) j.add("ratio", s.sigma_c_MPa / s.sigma_f_MPa / tr - 1);
  if (t.sigma_confined_MPa)
    j.add("sigma_confined", s.sigma_confined_MPa / *t.sigma_confined_MPa - 1);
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
  io::Json errors = errors_json(res.targets, res.outcome.fit.strengths);
  if (res.modulus)
    errors.add("modulus", res.modulus->sample_modulus_GPa / res.modulus->target_GPa - 1);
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

void report_fit(std::string& s, const CalibrationResult& res) {
  const CalibrationOutcome& r = res.outcome;
  const Targets& targets = res.targets;
  const ParameterSpace space = make_space(res.config);
  const Point& p = r.fit.point;
  auto sigma_of = [&](Param q) {
    // The space's unit box is the fit's (fit.free_names, parameter_sigma).
    const int i = space.free_index(q);
    if (i >= 0 && i < static_cast<int>(r.fit.parameter_sigma.size()))
      return "  (1-sigma " + shown(r.fit.parameter_sigma[i]) + " at " +
             shown(100 * res.config.scatter, "%.3g") + " % target scatter)";
    return std::string(i >= 0 ? "" : "  (fixed)");
  };
  appendf(s, "  sigma_n^b        %.5g MPa%s\n", p.sigma_n_MPa, sigma_of(Param::SigmaN).c_str());
  appendf(s, "  alpha            %.5g%s  (sigma_s^b %.5g MPa)\n", p.alpha(),
          sigma_of(Param::Alpha).c_str(), p.sigma_s_MPa);
  appendf(s, "  mu_b             %.5g%s\n", p.mu_b, sigma_of(Param::MuB).c_str());
  if (const std::optional<ModulusFit>& m = res.modulus)
    appendf(s, "  E (particle)     %.5g GPa: modulus %.4g GPa (%+.2f %%), %d compression runs\n",
            m->particle_E_GPa, m->sample_modulus_GPa,
            100 * (m->sample_modulus_GPa / m->target_GPa - 1), static_cast<int>(m->runs.size()));
  const auto& st = r.fit.strengths;
  auto err = [&](std::optional<double> t, double v) {
    return t ? " (" + shown(100 * (v / *t - 1), "%+.2f") + " %)" : std::string();
  };
  appendf(s, "  sigma_c          %.4g MPa%s\n", st.sigma_c_MPa,
          err(targets.sigma_c_MPa, st.sigma_c_MPa).c_str());
  appendf(s, "  sigma_f          %.4g MPa%s\n", st.sigma_f_MPa,
          err(targets.sigma_f_MPa, st.sigma_f_MPa).c_str());
  appendf(s, "  ratio            %.4g\n", st.sigma_c_MPa / st.sigma_f_MPa);
  if (targets.sigma_confined_MPa)
    appendf(s, "  sigma_confined   %.4g MPa%s\n", st.sigma_confined_MPa,
            err(targets.sigma_confined_MPa, st.sigma_confined_MPa).c_str());
  if (st.realizations > 1) s += ensemble_lines(st);
}

// The Jacobian of the report, one row per residual.
void report_sensitivity(std::string& s, const FitResult& fit) {
  appendf(s, "  sensitivity      d(relative error)/d(parameter), condition number %s (unit box):\n",
          shown(fit.condition_number).c_str());
  for (int i = 0; i < fit.jacobian_physical.rows(); ++i) {
    appendf(s, "    %-8s", fit.residual_names[i].c_str());
    for (int k = 0; k < fit.jacobian_physical.cols(); ++k)
      appendf(s, "  d/d%s %+.4g", fit.free_names[k].c_str(), fit.jacobian_physical(i, k));
    s += "\n";
  }
}

// The `icedem run` commands that reproduce the fitted runs.
void report_reproduce(std::string& s, const CalibrationResult& res) {
  const CalibrationConfig& c = res.config;
  std::string sets;
  for (const std::string& o : res.outcome.run_overrides) sets += " --set " + o;
  // The fitted strengths are ensemble means over the same seeds.
  if (c.realizations > 1) sets += " --realizations " + std::to_string(c.realizations);
  appendf(s, "  reproduce        icedem run %s%s\n", compression_path(c).c_str(), sets.c_str());
  appendf(s, "                   icedem run %s%s\n", bending_path(c).c_str(), sets.c_str());
  if (!c.replica_dt_fractions.empty()) {
    std::string l;
    for (double x : c.replica_dt_fractions) l += (l.empty() ? "" : ", ") + round_trip(x);
    appendf(s, "                   (each strength is the mean over --set run.dt_fraction=%s)\n",
            l.c_str());
  }
}

// The posterior in words.
void report_posterior(std::string& s, const CalibrationPosterior& p) {
  const PosteriorSamples& ps = p.result.samples;
  appendf(s, "posterior (target scatter %s / %s, %s; %d forward pairs, %d run now, ESS %.0f)\n",
          shown(p.options.scatter.sigma_c).c_str(), shown(p.options.scatter.sigma_f).c_str(),
          p.options.scatter.source.c_str(), p.result.evaluations, p.result.runs, ps.ess);
  for (size_t i = 0; i < p.free.size(); ++i)
    appendf(s, "  %-12s mean %.4g, sd %.3g, 95 %% interval [%.4g, %.4g]\n", p.free[i].c_str(),
            ps.mean[i], ps.sd[i], ps.q025[i], ps.q975[i]);
  const PredictiveCheck& pc = p.result.predictive;
  appendf(s, "  predictive   sigma_c median %s [%s, %s] MPa, sigma_f median %s [%s, %s] MPa\n",
          shown(pc.sigma_c.q50).c_str(), shown(pc.sigma_c.q025).c_str(),
          shown(pc.sigma_c.q975).c_str(), shown(pc.sigma_f.q50).c_str(),
          shown(pc.sigma_f.q025).c_str(), shown(pc.sigma_f.q975).c_str());
  if (p.targets.sigma_confined_MPa)
    appendf(s, "               sigma_confined median %s [%s, %s] MPa\n",
            shown(pc.sigma_confined.q50).c_str(), shown(pc.sigma_confined.q025).c_str(),
            shown(pc.sigma_confined.q975).c_str());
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
   .doc = "every relative error within the tolerance"},
  {.key = "status", .type = "text", .formats = kEveryFormat,
   .get = [](const Res& r) -> CalibrationValue { return to_string(r.outcome.status); },
   .doc = "the verdict: \"converged\", or why the search stopped short (\"unreachable\", ...)"},
  {.key = "reason", .type = "text",
   .get = outcome_value<&CalibrationOutcome::reason>,
   .doc = "the verdict in a sentence for people"},
  {.key = "converged", .type = "bool",
   .get = [](const Res& r) -> CalibrationValue { return r.outcome.fit.converged; },
   .doc = "the optimiser stopped on its tolerance"},
  {.key = "reachable", .type = "bool",
   .get = outcome_value<&CalibrationOutcome::reachable>,
   .doc = "some point in the bounds reaches the targets"},
  {.key = "identifiable", .type = "bool",
   .get = outcome_value<&CalibrationOutcome::identifiable>,
   .doc = "the targets can fix every free parameter"},
  {.key = "targets", .section = Sec::Targets, .type = "object", .unit = "MPa, GPa",
   .doc = "dataset, sigma_c_MPa, sigma_f_MPa, ratio, sigma_confined_MPa, modulus_GPa: those given"},
  {.key = "constraint", .section = Sec::Constraint, .type = "object",
   .doc = "fix (\"alpha\", \"mu_b\", \"none\") and its value"},
  {.key = "method", .type = "text", .formats = kEveryFormat,
   .get = [](const Res& r) -> CalibrationValue { return to_string(r.config.method); },
   .doc = "the search method"},
  {.key = "start", .type = "text",
   .get = [](const Res& r) -> CalibrationValue {
     return r.config.method == Method::Scaling ? std::string("paper+scaling")
                                               : to_string(r.config.start);
   },
   .doc = "where the search began"},
  {.key = "start_table", .type = "bool",
   .get = [](const Res& r) -> CalibrationValue { return r.config.table_start != nullptr; },
   .doc = "the start was a response table's answer for the targets (--table)"},
  {.key = "free", .type = "list of text",
   .get = [](const Res& r) -> CalibrationValue { return r.outcome.fit.free_names; },
   .doc = "the free parameters"},
  {.key = "parameters", .section = Sec::Parameters, .type = "object", .unit = "MPa",
   .doc = "the fit: sigma_n_MPa, sigma_s_MPa, alpha, mu_b (empty without a fit)"},
  {.key = "achieved", .section = Sec::Achieved, .type = "object", .unit = "MPa, GPa",
   .doc = "its strengths sigma_c_MPa, sigma_f_MPa, their ratio, sigma_confined_MPa for that target (an ensemble: their standard errors)"},
  {.key = "relative_error", .section = Sec::RelativeError, .type = "object",
   .doc = "achieved / target - 1 of each target, and of the ratio two strengths imply"},
  {.key = "step", .section = Sec::Step, .type = "object",
   .present = [](const Res& r) { return fitted(r) && r.outcome.step.has_value(); },
   .when = "status discontinuous", .doc = "the cascade step that straddles the target"},
  {.key = "nearest_reachable", .section = Sec::NearestReachable, .type = "object",
   .present = [](const Res& r) { return fitted(r) && !r.outcome.feasible; },
   .when = "not feasible", .doc = "the best point's parameters and strengths"},
  {.key = "evaluations", .type = "integer",
   .get = outcome_value<&CalibrationOutcome::evaluations>,
   .doc = "forward pairs the fit cost (start + search)"},
  {.key = "start_evaluations", .type = "integer",
   .get = outcome_value<&CalibrationOutcome::start_evaluations>,
   .doc = "of those, by the start phase"},
  {.key = "search_evaluations", .type = "integer",
   .get = outcome_value<&CalibrationOutcome::search_evaluations>,
   .doc = "of those, by the optimiser"},
  {.key = "sensitivity_evaluations", .type = "integer",
   .get = outcome_value<&CalibrationOutcome::sensitivity_evaluations>,
   .doc = "forward pairs of the sensitivity stencil"},
  {.key = "reused_evaluations", .type = "integer",
   .get = outcome_value<&CalibrationOutcome::reused>,
   .doc = "journal rows reused from an earlier run"},
  {.key = "evaluations_to_tolerance", .type = "integer",
   .get = outcome_value<&CalibrationOutcome::evaluations_to_tolerance>,
   .doc = "distinct points until the first within tolerance, -1 if none"},
  {.key = "wall_s", .type = "number", .unit = "s",
   .get = outcome_value<&CalibrationOutcome::wall_s>,
   .doc = "wall time of start and search"},
  {.key = "wall_to_tolerance_s", .type = "number", .unit = "s",
   .get = outcome_value<&CalibrationOutcome::wall_to_tolerance>,
   .doc = "wall time until the first point within tolerance (null if none)"},
  {.key = "total_wall_s", .type = "number", .unit = "s",
   .get = outcome_value<&CalibrationOutcome::total_wall_s>,
   .doc = "wall time with the sensitivity"},
  {.key = "first_guess", .section = Sec::FirstGuess, .type = "object", .unit = "MPa",
   .doc = "the point the start phase began from"},
  {.key = "modulus_fit", .section = Sec::ModulusFit, .type = "object",
   .present = [](const Res& r) { return r.modulus.has_value(); }, .when = "a modulus target",
   .doc = "the particle modulus fitted first"},
  {.key = "sensitivity", .section = Sec::Sensitivity, .type = "object",
   .present = has_jacobian, .when = "a Jacobian",
   .doc = "free, residuals, jacobian_unit, jacobian_physical, singular_values, condition_number"},
  {.key = "uncertainty", .section = Sec::Uncertainty, .type = "object",
   .present = has_jacobian, .when = "a Jacobian",
   .doc = "the targets' scatter and the parameter_sigma it implies"},
  {.key = "identifiability", .type = "text",
   .get = [](const Res& r) -> CalibrationValue { return r.outcome.fit.identifiability; },
   .doc = "the free parameters against the independent targets, in words"},
  {.key = "run_overrides", .type = "list of text",
   .get = outcome_value<&CalibrationOutcome::run_overrides>,
   .doc = "the `icedem run --set` keys that reproduce the fit"},
  {.key = "replica_dt_fractions", .type = "list of numbers",
   .present = [](const Res& r) { return !r.config.replica_dt_fractions.empty(); },
   .get = [](const Res& r) -> CalibrationValue { return r.config.replica_dt_fractions; },
   .when = "replicas", .doc = "each point is the mean over run.dt_fraction = these"},
  {.key = "compression_config", .type = "text", .dem_only = true,
   .get = [](const Res& r) -> CalibrationValue { return compression_path(r.config); },
   .when = "always (Python: not with forward=)", .doc = "the compression run file"},
  {.key = "bending_config", .type = "text", .dem_only = true,
   .get = [](const Res& r) -> CalibrationValue { return bending_path(r.config); },
   .when = "always (Python: not with forward=)", .doc = "the bending run file"},
  {.key = "realizations", .type = "integer",
   .present = [](const Res& r) { return r.config.realizations > 1; },
   .get = [](const Res& r) -> CalibrationValue { return static_cast<long long>(r.config.realizations); },
   .when = "an ensemble", .doc = "samples per point"},
  {.key = "packings", .section = Sec::Packings, .type = "object",
   .present = [](const Res& r) { return r.config.realizations > 1; }, .when = "an ensemble",
   .doc = "the packing cache's use"},
  {.key = "validation", .section = Sec::Validation, .type = "object",
   .present = [](const Res& r) { return r.validation.has_value(); }, .when = "--validate",
   .doc = "the fit's forward validation on fresh runs"},
  {.key = "fresh_seeds", .section = Sec::FreshSeeds, .type = "object",
   .present = [](const Res& r) { return r.fresh_seeds.has_value(); },
   .when = "--validate, an ensemble", .doc = "the fit on as many fresh seeds"},
  {.key = "posterior", .section = Sec::Posterior, .type = "object",
   .present = [](const Res& r) { return r.posterior.has_value(); }, .when = "--posterior",
   .doc = "the posterior over the free parameters"},
  {.key = "out", .type = "text",
   .present = [](const Res& r) { return !r.out.empty(); },
   .get = [](const Res& r) -> CalibrationValue { return r.out; }, .when = "a journal",
   .doc = "the journal and result file"},
  {.key = "history", .section = Sec::History, .type = "object", .formats = kCalPython,
   .doc = "every point visited, as NumPy columns"},
  {.key = "result_toml", .section = Sec::ResultToml, .type = "text", .formats = kCalPython,
   .doc = "the calibration file with [fitted] (empty without a fit)"},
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

std::string result_report(const CalibrationResult& res) {
  const CalibrationConfig& c = res.config;
  const CalibrationOutcome& r = res.outcome;
  std::string s;
  appendf(s, "calibration of %s, constraint %s, method %s\n", targets_text(c, res.targets).c_str(),
          constraint_text(c).c_str(), to_string(c.method).c_str());
  appendf(s, "  feasible         %s (%s): %s\n", r.feasible ? "yes" : "NO",
          to_string(r.status).c_str(), r.reason.c_str());
  if (!r.fit.parameters.empty()) report_fit(s, res);
  appendf(s,
          "  evaluations      %d forward pairs (start %d, search %d; %d reused from the journal), "
          "first within tolerance: %d; sensitivity %d more\n",
          r.evaluations, r.start_evaluations, r.search_evaluations, r.reused,
          r.evaluations_to_tolerance, r.sensitivity_evaluations);
  appendf(s, "  wall time        %.1f s to the fit, %.1f s with the sensitivity\n", r.wall_s,
          r.total_wall_s);
  if (r.fit.jacobian.size() > 0) report_sensitivity(s, r.fit);
  appendf(s, "  identifiability  %s\n", r.fit.identifiability.c_str());
  if (!r.run_overrides.empty()) report_reproduce(s, res);
  if (res.fresh_seeds) s += fresh_seed_text(*res.fresh_seeds);
  if (res.validation)
    s += "forward validation (fresh runs):\n" + validation_table(*res.validation, res.targets);
  if (!res.out.empty()) appendf(s, "  result           %s\n", res.out.c_str());
  if (res.posterior) report_posterior(s, *res.posterior);
  return s;
}

}  // namespace cal
