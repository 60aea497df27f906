#include "calibrate/workflow/calibration_posterior.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "calibrate/problem/report_text.h"

namespace cal {

namespace {

std::string describe(const Evaluation& e) {
  std::string s = "#" + std::to_string(e.index) + " sigma_n " +
                  formatted(e.point.sigma_n_MPa, "%.5g") + " MPa, alpha " +
                  formatted(e.point.alpha()) + ", mu_b " + formatted(e.point.mu_b);
  if (!e.ok) return s + " -> rejected: " + e.strengths.message;
  const std::string confined = std::isfinite(e.strengths.sigma_confined_MPa)
                                   ? ", sigma_confined " + formatted(e.strengths.sigma_confined_MPa)
                                   : std::string();
  return s + " -> sigma_c " + formatted(e.strengths.sigma_c_MPa) + ", sigma_f " +
         formatted(e.strengths.sigma_f_MPa) + confined + " MPa (" + formatted(e.wall_s, "%.1f") +
         " s)";
}

// One value per free parameter as {name: value}.
io::Json per_name(const std::vector<std::string>& names, const std::vector<double>& v) {
  io::Json j;
  for (size_t i = 0; i < names.size() && i < v.size(); ++i) j.add(names[i], v[i]);
  return j;
}

io::Json quantiles_json(const Quantiles& q) {
  io::Json j;
  j.add("q025", q.q025).add("median", q.q50).add("q975", q.q975);
  return j;
}

// The value of free parameter `name` at a point.
double value_of(const Point& p, const std::string& name) {
  return ParameterSpace::named(p).at(name);
}

std::vector<double> rows(const std::vector<std::vector<double>>& m) {
  std::vector<double> v;
  for (const auto& r : m) v.insert(v.end(), r.begin(), r.end());
  return v;
}

}  // namespace

ModelScatter realization_scatter(const Evaluation& e) {
  // A forward that averages packing realizations (calibrate/dem/ensemble.h) measures the standard
  // error of each mean: the model's own scatter at that point, relative to the mean. A single
  // run per point measures none. (A point read back from a journal carries no standard error.)
  const Strengths& s = e.strengths;
  ModelScatter m;
  if (s.realizations <= 1) return m;
  const auto relative = [](double sem, double mean) {
    return std::isfinite(sem) && mean > 0 ? sem / mean : 0.0;
  };
  m.sigma_c = relative(s.sigma_c_sem_MPa, s.sigma_c_MPa);
  m.sigma_f = relative(s.sigma_f_sem_MPa, s.sigma_f_MPa);
  m.sigma_confined = relative(s.sigma_confined_sem_MPa, s.sigma_confined_MPa);
  return m;
}

PosteriorOptions posterior_options(const CalibrationConfig& c, const std::vector<double>& centre) {
  PosteriorOptions o;
  const bool own = c.posterior_scatter_c > 0 || c.posterior_scatter_f > 0;
  o.scatter.sigma_c = c.posterior_scatter_c > 0 ? c.posterior_scatter_c : c.scatter;
  o.scatter.sigma_f = c.posterior_scatter_f > 0 ? c.posterior_scatter_f : c.scatter;
  o.scatter.ratio = c.scatter;
  o.scatter.sigma_confined = c.scatter;  // the confined target has no scatter key of its own
  o.scatter.source =
      own ? "posterior.scatter_sigma_c / scatter_sigma_f (given)"
          : "targets.scatter (given" +
                std::string(c.scatter == 0.1 ? "; the default, an assumption)" : ")");
  if (own && c.sigma_confined_MPa > 0) o.scatter.source += "; sigma_confined: targets.scatter";
  o.model_scatter = c.posterior_model_scatter;
  o.model_scatter_of = realization_scatter;
  if (!centre.empty()) o.centre = centre;
  o.design_points = c.posterior_design_points;
  o.design_width = c.posterior_design_width;
  o.iterations = c.posterior_iterations;
  o.batch = c.posterior_batch;
  o.predictive = c.posterior_predictive;
  o.samples = c.posterior_samples;
  o.threads = c.threads;
  o.seed = static_cast<unsigned>(c.seed);
  return o;
}

CalibrationPosterior run_posterior(const CalibrationConfig& c, const DemForward& forward,
                                   const CalibrationOutcome& outcome, JournalFile* journal,
                                   const CalibrationLog& log, const BatchExecutor& executor) {
  const auto t0 = std::chrono::steady_clock::now();
  auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  CalibrationPosterior p;
  p.targets = make_targets(c);
  const ParameterSpace space = make_space(c);
  p.free = space.free_names();
  std::vector<double> centre;
  if (outcome.fit.strengths.ok && !outcome.fit.parameters.empty()) {
    p.point_fit = outcome.fit.point;
    centre = outcome.fit.unit.empty() ? space.to_unit(outcome.fit.point) : outcome.fit.unit;
  }
  p.options = posterior_options(c, centre);

  std::string phase = "posterior-design";
  const Journal on_run = [&](const Evaluation& e) {
    if (journal) journal->append(e, seconds());
    if (log) log("[" + phase + "] " + describe(e));
  };
  Objective objective(forward.forward(), space, p.targets, on_run);
  if (executor) objective.set_executor(executor);
  if (journal) objective.preload(journal->evaluations());
  if (log)
    log("posterior: " +
        std::string(centre.empty() ? "over the whole box" : "around the point fit") +
        ", target scatter " + formatted(100 * p.options.scatter.sigma_c, "%.3g") + " % / " +
        formatted(100 * p.options.scatter.sigma_f, "%.3g") + " % (" + p.options.scatter.source +
        ")");
  p.result = sample_posterior(objective, p.options, [&](const std::string& name) {
    phase = name;
    if (journal) journal->set_phase(name);
  });
  p.wall_s = seconds();
  return p;
}

std::vector<CalibrationPosterior> run_pair_posteriors(const CalibrationConfig& c,
                                                      const DemForward& forward,
                                                      const std::vector<InvertRow>& rows,
                                                      const CalibrationLog& log,
                                                      const BatchExecutor& executor) {
  const auto t0 = std::chrono::steady_clock::now();
  const ParameterSpace space = make_space(c);
  std::vector<PosteriorProblem> problems;
  std::vector<CalibrationPosterior> out;
  for (const InvertRow& r : rows) {
    CalibrationPosterior p;
    p.free = space.free_names();
    p.targets.sigma_c_MPa = r.pair.sigma_c_MPa;
    p.targets.sigma_f_MPa = r.pair.sigma_f_MPa;
    PosteriorProblem pr{p.targets, {}};
    if (r.feasible && std::isfinite(r.point.sigma_n_MPa)) {
      p.point_fit = r.point;
      pr.centre = space.to_unit(r.point);
    }
    p.options = posterior_options(c, pr.centre ? *pr.centre : std::vector<double>{});
    problems.push_back(pr);
    out.push_back(p);
  }
  if (out.empty()) return out;
  std::string phase = "posterior-design";
  const Journal on_run = [&](const Evaluation& e) {
    if (log) log("[" + phase + "] " + describe(e));
  };
  Objective objective(forward.forward(), space, problems[0].targets, on_run);
  if (executor) objective.set_executor(executor);
  const std::vector<PosteriorResult> results = sample_posteriors(
      objective, problems, out[0].options, [&](const std::string& name) { phase = name; });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (size_t i = 0; i < out.size(); ++i) {
    out[i].result = results[i];
    out[i].wall_s = wall;
  }
  return out;
}

namespace {

// The 95 % intervals per parameter.
io::Json ci95_json(const CalibrationPosterior& p) {
  const PosteriorSamples& s = p.result.samples;
  io::Json ci;
  for (size_t i = 0; i < p.free.size(); ++i)
    ci.add(p.free[i], std::vector<double>{s.q025[i], s.q975[i]});
  return ci;
}

// Row i of the correlation matrix under the name of parameter i.
io::Json correlation_json(const CalibrationPosterior& p) {
  const PosteriorSamples& s = p.result.samples;
  io::Json corr;
  for (size_t i = 0; i < p.free.size(); ++i) {
    std::vector<double> row;
    for (size_t k = 0; k < p.free.size(); ++k) row.push_back(s.correlation(i, k));
    corr.add(p.free[i], row);
  }
  return corr;
}

// The posterior's principal axes in the unit box (the weighted covariance of the unit samples):
// {"sd": the sd along each axis, largest first, "axis": the largest one's components per free
// parameter}. A ridge is one axis far longer than the others; a third target shrinks it.
io::Json principal_json(const CalibrationPosterior& p) {
  const PosteriorSamples& s = p.result.samples;
  const int k = static_cast<int>(p.free.size());
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(k);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(k, k);
  for (size_t n = 0; n < s.unit.size(); ++n)
    for (int i = 0; i < k; ++i) mean(i) += s.weights[n] * s.unit[n][i];
  for (size_t n = 0; n < s.unit.size(); ++n)
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < k; ++j)
        cov(i, j) += s.weights[n] * (s.unit[n][i] - mean(i)) * (s.unit[n][j] - mean(j));
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  std::vector<double> sd;
  for (int i = k - 1; i >= 0; --i) sd.push_back(std::sqrt(std::max(eig.eigenvalues()(i), 0.0)));
  std::vector<double> axis;
  if (k > 0) {
    const Eigen::VectorXd a = eig.eigenvectors().col(k - 1);
    Eigen::Index top = 0;
    a.cwiseAbs().maxCoeff(&top);
    const double sign = a(top) < 0 ? -1 : 1;  // its largest component positive
    for (int i = 0; i < k; ++i) axis.push_back(sign * a(i));
  }
  io::Json j;
  j.add("sd", sd).add("axis", per_name(p.free, axis));
  return j;
}

// The three scatters of the likelihood (measurement, model, surrogate) and their sum.
io::Json scatter_json(const CalibrationPosterior& p) {
  const PosteriorResult& r = p.result;
  const TargetScatter& t = p.options.scatter;
  io::Json sc, meas, model, sur;
  const bool confined = p.targets.sigma_confined_MPa.has_value();
  meas.add("sigma_c", t.sigma_c).add("sigma_f", t.sigma_f);
  if (confined) meas.add("sigma_confined", t.sigma_confined);
  meas.add("source", t.source);
  model.add("sigma_c", r.model.sigma_c).add("sigma_f", r.model.sigma_f);
  if (confined) model.add("sigma_confined", r.model.sigma_confined);
  model.add("source", p.options.model_scatter > 0
                          ? std::string("posterior.model_scatter (given)")
                          : std::string("realizations' standard error (0: one realization)"));
  // The quadratic's residual sd (the process's signal), the process's noise and length, per
  // output: log sigma_c, log sigma_f and, with a confined target, log sigma_confined.
  const int outputs = confined ? 3 : 2;
  auto first = [&](const Surrogate::Outputs& v) {
    return std::vector<double>(v.data(), v.data() + outputs);
  };
  std::vector<std::string> names = {"log sigma_c", "log sigma_f", "log sigma_confined"};
  names.resize(static_cast<std::size_t>(outputs));
  sur.add("residual_sd", first(r.surrogate.rms()))
      .add("noise_sd", first(r.surrogate.noise()))
      .add("length", first(r.surrogate.length()))
      .add("outputs", names);
  sc.add("measurement", meas).add("model", model).add("surrogate", sur);
  sc.add("likelihood_sd", r.sd).add("likelihood_targets", p.targets.names());
  return sc;
}

// The point fit's values and whether all lie inside the 95 % intervals.
io::Json point_fit_json(const CalibrationPosterior& p, const Point& fit) {
  const PosteriorSamples& s = p.result.samples;
  io::Json f;
  bool inside = true;
  for (size_t i = 0; i < p.free.size(); ++i) {
    const double v = value_of(fit, p.free[i]);
    f.add(p.free[i], v);
    inside = inside && s.q025[i] <= v && v <= s.q975[i];
  }
  f.add("inside_ci95", inside);
  return f;
}

// The predictive check: strengths of forward runs at posterior draws against the targets.
io::Json predictive_json(const CalibrationPosterior& p) {
  const PredictiveCheck& pc = p.result.predictive;
  int ok = 0;
  for (const Evaluation& e : pc.runs) ok += e.ok;
  io::Json pr, tg, err, sur;
  pr.add("draws", static_cast<int>(pc.runs.size())).add("ok", ok);
  pr.add("sigma_c_MPa", quantiles_json(pc.sigma_c)).add("sigma_f_MPa", quantiles_json(pc.sigma_f));
  // The targets with their measurement scatter as a 95 % band (lognormal).
  auto band = [](double v, double sd) {
    io::Json b;
    b.add("value", v).add("q025", v * std::exp(-1.96 * sd)).add("q975", v * std::exp(1.96 * sd));
    return b;
  };
  if (p.targets.sigma_c_MPa) {
    tg.add("sigma_c_MPa", band(*p.targets.sigma_c_MPa, p.options.scatter.sigma_c));
    err.add("sigma_c", pc.sigma_c.q50 / *p.targets.sigma_c_MPa - 1);
  }
  if (p.targets.sigma_f_MPa) {
    tg.add("sigma_f_MPa", band(*p.targets.sigma_f_MPa, p.options.scatter.sigma_f));
    err.add("sigma_f", pc.sigma_f.q50 / *p.targets.sigma_f_MPa - 1);
  }
  sur.add("sigma_c", pc.surrogate_error_c).add("sigma_f", pc.surrogate_error_f);
  if (p.targets.sigma_confined_MPa) {
    pr.add("sigma_confined_MPa", quantiles_json(pc.sigma_confined));
    tg.add("sigma_confined_MPa",
           band(*p.targets.sigma_confined_MPa, p.options.scatter.sigma_confined));
    err.add("sigma_confined", pc.sigma_confined.q50 / *p.targets.sigma_confined_MPa - 1);
    sur.add("sigma_confined", pc.surrogate_error_confined);
  }
  pr.add("target", tg).add("median_relative_error", err).add("surrogate_error", sur);
  return pr;
}

}  // namespace

io::Json posterior_json(const CalibrationPosterior& p) {
  const PosteriorResult& r = p.result;
  const PosteriorSamples& s = r.samples;
  io::Json j;
  j.add("method",
        p.targets.sigma_confined_MPa
            ? "iterative Bayesian filtering on a surrogate: quadratic plus Gaussian process in log "
              "sigma_c, log sigma_f and log sigma_confined, importance sampling, forward batches "
              "drawn from the posterior"
            : "iterative Bayesian filtering on a surrogate: quadratic plus Gaussian process in log "
              "sigma_c and log sigma_f, importance sampling, forward batches drawn from the "
              "posterior");
  j.add("meaning",
        "uncertainty of the parameters of one ice given its measured strengths (measurement "
        "scatter, model scatter, surrogate error); how much ice varies between conditions is not "
        "in it: calibrate each condition for that");
  j.add("free", p.free);
  j.add("mean", per_name(p.free, s.mean)).add("sd", per_name(p.free, s.sd));
  j.add("median", per_name(p.free, s.q50));
  j.add("ci95", ci95_json(p)).add("correlation", correlation_json(p));
  j.add("unit_principal", principal_json(p));
  j.add("effective_sample_size", s.ess).add("samples", static_cast<int>(s.weights.size()));
  j.add("forward_evaluations", r.evaluations)
      .add("forward_runs", r.runs)
      .add("reused_evaluations", r.evaluations - r.runs)
      .add("design_evaluations", r.design_runs)
      .add("refinement_evaluations", r.refine_runs)
      .add("predictive_evaluations", static_cast<int>(r.predictive.runs.size()))
      .add("rejected", r.failures)
      .add("iterations", r.iterations)
      .add("converged", r.converged)
      .add("wall_s", p.wall_s);
  j.add("scatter", scatter_json(p));
  if (p.point_fit) j.add("point_fit", point_fit_json(p, *p.point_fit));
  j.add("predictive", predictive_json(p));
  return j;
}

void add_posterior_arrays(const CalibrationPosterior& p, ResultRecord& rec) {
  const PosteriorSamples& s = p.result.samples;
  const unsigned long long n = s.weights.size(), k = p.free.size();
  rec.arrays["posterior_samples"] = {rows(s.physical), {n, k}};
  rec.arrays["posterior_unit"] = {rows(s.unit), {n, k}};
  rec.arrays["posterior_weights"] = {s.weights, {}};
  // Columns sigma_c, sigma_f and, with a confined target, sigma_confined [MPa].
  const bool confined = p.targets.sigma_confined_MPa.has_value();
  std::vector<std::vector<double>> pts, str;
  for (const Evaluation& e : p.result.predictive.runs) {
    pts.push_back({e.point.sigma_n_MPa, e.point.sigma_s_MPa, e.point.mu_b});
    str.push_back({e.ok ? e.strengths.sigma_c_MPa : kNaN, e.ok ? e.strengths.sigma_f_MPa : kNaN});
    if (confined) str.back().push_back(e.ok ? e.strengths.sigma_confined_MPa : kNaN);
  }
  const unsigned long long m = pts.size();
  if (m > 0) {
    rec.arrays["predictive_points"] = {rows(pts), {m, 3}};
    rec.arrays["predictive_strengths"] = {rows(str), {m, confined ? 3ull : 2ull}};
  }
  std::string names;
  for (const std::string& f : p.free) names += (names.empty() ? "" : " ") + f;
  rec.texts["posterior_free"] = names;
  rec.attributes["posterior"] = "true";
}

}  // namespace cal
