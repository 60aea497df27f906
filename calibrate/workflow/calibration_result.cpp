#include "calibrate/workflow/calibration_result.h"

#include <Eigen/Core>
#include <cmath>
#include <filesystem>

#include "calibrate/dem/ensemble.h"
#include "calibrate/problem/report_text.h"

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
              shown(100 * row.err_f, "%+.2f") + " %");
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

// The fit's entries of the result document: parameters, achieved, errors, the step straddling
// the target, and (not feasible) the nearest reachable point.
void add_fit_json(io::Json& j, const CalibrationOutcome& r, const Targets& targets,
                  const std::optional<ModulusFit>& modulus) {
  if (r.fit.parameters.empty()) {
    j.raw("parameters", "{}").raw("achieved", "{}").raw("relative_error", "{}");
    return;
  }
  j.add("parameters", params_json(r.fit.point));
  io::Json achieved = achieved_json(r.fit.strengths),
           errors = errors_json(targets, r.fit.strengths);
  if (modulus) {
    achieved.add("modulus_GPa", modulus->sample_modulus_GPa);
    errors.add("modulus", modulus->sample_modulus_GPa / modulus->target_GPa - 1);
  }
  j.add("achieved", achieved);
  j.add("relative_error", errors);
  if (r.step) {
    // The cascade step that straddles the target (status discontinuous).
    io::Json st;
    st.add("parameter", to_string(r.step->parameter))
        .add("quantity", to_string(r.step->quantity))
        .add("target", r.step->target)
        .add("below", io::Json()
                          .add(to_string(r.step->parameter), r.step->below_t)
                          .add("value", r.step->below_value)
                          .add("sigma_n_MPa", r.step->below_sigma_n))
        .add("above", io::Json()
                          .add(to_string(r.step->parameter), r.step->above_t)
                          .add("value", r.step->above_value)
                          .add("sigma_n_MPa", r.step->above_sigma_n));
    j.add("step", st);
  }
  if (!r.feasible) {
    io::Json n;
    n.add("parameters", params_json(r.fit.point)).add("achieved", achieved_json(r.fit.strengths));
    j.add("nearest_reachable", n);
  }
}

// The sensitivity and the uncertainty of the result document (with a Jacobian).
void add_sensitivity_json(io::Json& j, const FitResult& fit, double scatter) {
  io::Json s;
  s.add("free", fit.free_names)
      .add("residuals", fit.residual_names)
      .raw("jacobian_unit", json_matrix(fit.jacobian))
      .raw("jacobian_physical", json_matrix(fit.jacobian_physical))
      .add("singular_values",
           std::vector<double>(fit.singular_values.data(),
                               fit.singular_values.data() + fit.singular_values.size()))
      .add("condition_number", fit.condition_number);
  j.add("sensitivity", s);
  io::Json u, sig;
  for (size_t i = 0; i < fit.free_names.size() && i < fit.parameter_sigma.size(); ++i)
    sig.add(fit.free_names[i], fit.parameter_sigma[i]);
  u.add("scatter", scatter).add("parameter_sigma", sig);
  j.add("uncertainty", u);
}

// The fitted parameters and strengths of the report, each with its 1-sigma or "(fixed)".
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
}

std::vector<double> row_major(const Eigen::MatrixXd& m) {
  std::vector<double> v;
  for (int i = 0; i < m.rows(); ++i)
    for (int k = 0; k < m.cols(); ++k) v.push_back(m(i, k));
  return v;
}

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
          fresh_seed_check(forward, fit.point, r.targets, c.realizations, c.realizations);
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

io::Json result_json(const CalibrationResult& res) {
  const CalibrationConfig& c = res.config;
  const Targets& targets = res.targets;
  const CalibrationOutcome& r = res.outcome;
  io::Json j;
  j.add("feasible", r.feasible).add("status", to_string(r.status)).add("reason", r.reason);
  j.add("converged", r.fit.converged)
      .add("reachable", r.reachable)
      .add("identifiable", r.identifiable);
  io::Json t;
  if (!c.dataset.empty()) t.add("dataset", c.dataset);
  if (targets.sigma_c_MPa) t.add("sigma_c_MPa", *targets.sigma_c_MPa);
  if (targets.sigma_f_MPa) t.add("sigma_f_MPa", *targets.sigma_f_MPa);
  if (targets.ratio) t.add("ratio", *targets.ratio);
  if (res.modulus) t.add("modulus_GPa", res.modulus->target_GPa);
  j.add("targets", t);
  io::Json k;
  k.add("fix", to_string(c.fix));
  if (c.fix != Fix::None) k.add("value", c.fix_value);
  j.add("constraint", k);
  j.add("method", to_string(c.method))
      .add("start",
           c.method == Method::Scaling ? std::string("paper+scaling") : to_string(c.start));
  j.add("free", r.fit.free_names);
  add_fit_json(j, r, targets, res.modulus);
  j.add("evaluations", r.evaluations)
      .add("start_evaluations", r.start_evaluations)
      .add("search_evaluations", r.search_evaluations)
      .add("sensitivity_evaluations", r.sensitivity_evaluations)
      .add("reused_evaluations", r.reused)
      .add("evaluations_to_tolerance", r.evaluations_to_tolerance)
      .add("wall_s", r.wall_s)
      .add("wall_to_tolerance_s", r.wall_to_tolerance)
      .add("total_wall_s", r.total_wall_s);
  j.add("first_guess", params_json(r.first_guess));
  if (res.modulus) j.add("modulus_fit", modulus_json(*res.modulus));
  if (r.fit.jacobian.size() > 0) add_sensitivity_json(j, r.fit, c.scatter);
  j.add("identifiability", r.fit.identifiability);
  j.add("run_overrides", r.run_overrides);
  if (!c.replica_dt_fractions.empty()) {
    // Each point is a mean: the runs are run_overrides plus run.dt_fraction=<each of these>.
    j.add("replica_dt_fractions", c.replica_dt_fractions);
  }
  j.add("compression_config", compression_path(c)).add("bending_config", bending_path(c));
  if (c.realizations > 1)
    j.add("realizations", c.realizations).add("packings", packing_cache_json());
  if (res.validation) j.add("validation", validation_json(*res.validation));
  if (res.fresh_seeds) j.add("fresh_seeds", fresh_seed_json(*res.fresh_seeds));
  if (res.posterior) j.add("posterior", posterior_json(*res.posterior));
  if (!res.out.empty()) j.add("out", res.out);
  return j;
}

std::string result_toml(const CalibrationResult& r) {
  CalibrationConfig c = r.config;
  const Point& p = r.outcome.fit.point;
  c.compression = std::filesystem::absolute(compression_path(c)).string();
  c.bending = std::filesystem::absolute(bending_path(c)).string();
  c.fitted_sigma_n = p.sigma_n_MPa;
  c.fitted_alpha = p.alpha();
  c.fitted_mu_b = p.mu_b;
  return "# Written by icedem calibrate: the problem, and the fitted parameters in [fitted].\n"
         "# icedem validate reads it (from the result file or saved as a .toml).\n\n" +
         to_toml(c);
}

ResultRecord result_record(const CalibrationResult& res) {
  const CalibrationOutcome& r = res.outcome;
  ResultRecord rec;
  rec.attributes = {{"feasible", r.feasible ? "true" : "false"},
                    {"status", to_string(r.status)},
                    {"method", to_string(res.config.method)}};
  rec.texts = {{"result_json", result_json(res).str()},
               {"result_toml", result_toml(res)},
               {"identifiability", r.fit.identifiability}};
  if (!r.fit.parameters.empty()) {
    const Point& p = r.fit.point;
    rec.arrays["point"] = {{p.sigma_n_MPa, p.sigma_s_MPa, p.mu_b}, {}};
    rec.arrays["residuals"] = {r.fit.residuals, {}};
  }
  if (r.fit.jacobian.size() > 0) {
    const unsigned long long m = r.fit.jacobian.rows(), k = r.fit.jacobian.cols();
    rec.arrays["jacobian_unit"] = {row_major(r.fit.jacobian), {m, k}};
    rec.arrays["jacobian_physical"] = {row_major(r.fit.jacobian_physical), {m, k}};
    rec.arrays["parameter_sigma"] = {r.fit.parameter_sigma, {}};
  }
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
