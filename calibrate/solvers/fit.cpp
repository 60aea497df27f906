#include "calibrate/solvers/fit.h"

#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "calibrate/problem/report_text.h"
#include "calibrate/solvers/ceres_fit.h"
#include "calibrate/solvers/nlopt_fit.h"

namespace cal {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s;
}

// sigma_c, sigma_f and sigma_confined are independent; the ratio is c / f, so it adds
// information only when at most one of them is a target.
int independent_targets(const Targets& t) {
  const int n = int(t.sigma_c_MPa.has_value()) + int(t.sigma_f_MPa.has_value());
  return n + (t.ratio && n < 2 ? 1 : 0) + int(t.sigma_confined_MPa.has_value());
}

// Numerical rank with a relative threshold: a DEM Jacobian is never exactly singular.
int rank_of(const Eigen::VectorXd& sv) {
  if (sv.size() == 0 || sv(0) <= 0) return 0;
  return static_cast<int>((sv.array() > 1e-8 * sv(0)).count());
}

// Jacobian, singular values, condition number and Gauss-Newton uncertainty at the best point.
void add_sensitivity(FitResult& r, Objective& objective, const FitOptions& options) {
  const ParameterSpace& space = objective.space();
  const int k = space.dim();
  const SensitivityStencil stencil = options.stencil == SensitivityStencil::Auto
                                         ? choose_stencil(space, objective.targets())
                                         : options.stencil;
  const Stencil s =
      sensitivity_stencil(objective, stencil, r.unit, options.fd_step, options.threads);
  if (!s.ok) {
    r.identifiability += "\nsensitivity: a difference stencil point failed; no Jacobian";
    return;
  }
  r.stencil = stencil;
  const int m = static_cast<int>(s.jacobian.rows());
  r.jacobian = s.jacobian;
  r.jacobian_physical = s.jacobian;
  for (int j = 0; j < k; ++j) r.jacobian_physical.col(j) /= space.dphysical_du(j, r.unit[j]);

  Eigen::JacobiSVD<Eigen::MatrixXd> svd(r.jacobian);
  r.singular_values = svd.singularValues();
  const int rank = rank_of(r.singular_values);  // <= min(m, k)
  r.condition_number = rank < k ? kInf : r.singular_values(0) / r.singular_values(k - 1);

  // A target with relative scatter s moves its unweighted relative error by s, so the
  // covariance uses J0 = W^-1 J (rows divided by the weights): Cov = s^2 (J0^T J0)^-1.
  const std::vector<double> w = objective.targets().weights();
  Eigen::MatrixXd J0 = r.jacobian_physical;
  for (int i = 0; i < m; ++i) J0.row(i) /= w[i];
  Eigen::JacobiSVD<Eigen::MatrixXd> svd0(J0, Eigen::ComputeThinV);
  const Eigen::VectorXd sv0 = svd0.singularValues();
  r.parameter_sigma.assign(k, kInf);
  if (rank == k && rank_of(sv0) == k) {
    const Eigen::MatrixXd V = svd0.matrixV();
    for (int j = 0; j < k; ++j) {
      double var = 0;
      for (int i = 0; i < k; ++i) var += V(j, i) * V(j, i) / (sv0(i) * sv0(i));
      r.parameter_sigma[j] = options.scatter * std::sqrt(var);
    }
  }
  r.identifiability += "\nJacobian at the best point: rank " + std::to_string(rank) + " of " +
                       std::to_string(k) + ", condition number " +
                       formatted(r.condition_number, "%.6g");
  if (rank == k && r.condition_number > 1e4)
    r.identifiability += " (nearly rank deficient: some combination is poorly determined)";
}

}  // namespace

void FitOptions::validate() const {
  if (method == Method::Scaling)
    throw std::invalid_argument("method = '" + to_string(method) +
                                "' is unknown (allowed: " + join(fit_methods()) + ")");
  if (max_evaluations < 1)
    throw std::invalid_argument("max_evaluations = " + std::to_string(max_evaluations) +
                                " must be >= 1");
  if (!(rel_tolerance > 0 && rel_tolerance < 1))
    throw std::invalid_argument("rel_tolerance = " + formatted(rel_tolerance, "%.6g") +
                                " must be in (0, 1)");
  if (!(fd_step > 0 && fd_step <= 0.5))
    throw std::invalid_argument("fd_step = " + formatted(fd_step, "%.6g") +
                                " must be in (0, 0.5] of the unit box");
  if (threads < 1 || threads > 1024)
    throw std::invalid_argument("threads = " + std::to_string(threads) + " must be in [1, 1024]");
  if (!(initial_step > 0 && initial_step <= 0.5))
    throw std::invalid_argument("initial_step = " + formatted(initial_step, "%.6g") +
                                " must be in (0, 0.5]");
  if (!(global_share > 0 && global_share <= 1))
    throw std::invalid_argument("global_share = " + formatted(global_share, "%.6g") +
                                " must be in (0, 1]");
  if (restarts < 0 || restarts > 100)
    throw std::invalid_argument("restarts = " + std::to_string(restarts) + " must be in [0, 100]");
  if (!(scatter > 0 && std::isfinite(scatter)))
    throw std::invalid_argument("scatter = " + formatted(scatter, "%.6g") +
                                " must be finite and > 0");
}

std::string to_string(FitStop s) {
  return std::string(kFitStopNames.at(static_cast<std::size_t>(s)));
}

const std::vector<std::string>& fit_methods() {
  static const std::vector<std::string> m(kMethodNames.begin() + 1, kMethodNames.end());
  return m;
}

bool identifiable(const ParameterSpace& space, const Targets& targets) {
  if (space.dim() > independent_targets(targets)) return false;
  // docs/model.md 9: the ratio does not depend on sigma_n^b, so a ratio alone cannot fix it.
  if (space.is_free(Param::SigmaN) && !targets.sigma_c_MPa && !targets.sigma_f_MPa &&
      !targets.sigma_confined_MPa)
    return false;
  return true;
}

std::string identifiability_report(const ParameterSpace& space, const Targets& targets) {
  const int k = space.dim(), m = independent_targets(targets);
  std::string s = "free parameters (" + std::to_string(k) + "): " + join(space.free_names()) +
                  "; independent targets (" + std::to_string(m) + "): " + join(targets.names());
  if (targets.ratio && m < targets.count())
    s += "\nthe ratio target is sigma_c / sigma_f: it weighs their balance but adds no information";
  const bool ratio_only =
      !targets.sigma_c_MPa && !targets.sigma_f_MPa && !targets.sigma_confined_MPa;
  if (k > m) {
    s += "\nNOT IDENTIFIABLE: " + std::to_string(k) + " unknowns, " + std::to_string(m) +
         " independent targets, so a " + std::to_string(k - m) +
         "-dimensional family of parameter sets matches the data equally well. With stiffness "
         "fixed, sigma_c / sigma_n^b and sigma_f / sigma_n^b depend only on (alpha, mu_b) "
         "(docs/model.md 9): fix alpha (the paper fixes alpha = 1) or mu_b, or add a target "
         "(the confined prism's strength, --sigma-confined, is the third).";
  } else if (space.is_free(Param::SigmaN) && ratio_only) {
    s += "\nNOT IDENTIFIABLE: the ratio sigma_c / sigma_f does not depend on sigma_n^b "
         "(docs/model.md 9); fix sigma_n_MPa or add a strength target.";
  } else {
    s += "\nidentifiable: the targets can fix every free parameter";
    if (k < m) s += " (overdetermined: least squares, not every residual may reach tolerance)";
    if (k > 0 && ratio_only) s += "; the ratio fixes only (alpha, mu_b), sigma_n^b stays as given";
  }
  return s;
}

namespace {

// What fit() and sensitivity_at_start() share: the checks, the identifiability verdict, the
// search (budget max_evaluations; it returns its Stop), then the best point with its
// sensitivity and the counts of this call.
template <class Search>
FitResult fit_with(Objective& objective, const FitOptions& options, Search&& search) {
  try {
    options.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("fit options: " + std::string(e.what()));
  }
  objective.space().validate();
  objective.targets().validate();
  if (options.sensitivity && options.stencil == SensitivityStencil::ScalingLaw &&
      choose_stencil(objective.space(), objective.targets()) != SensitivityStencil::ScalingLaw)
    throw std::invalid_argument(
        "fit options: stencil = 'scaling_law' needs sigma_n_MPa free with at most one of alpha, "
        "mu_b, no sigma_s_MPa and no sigma_confined target");
  const auto start = std::chrono::steady_clock::now();
  const ParameterSpace& space = objective.space();

  FitResult r;
  r.method = options.method;
  r.free_names = space.free_names();
  r.residual_names = objective.targets().names();
  r.identifiable = identifiable(space, objective.targets());
  r.identifiability = identifiability_report(space, objective.targets());
  auto stopped = [&r](const Stop& s) { r.stop = s.kind, r.stop_reason = s.text; };
  if (!r.identifiable && !options.allow_underdetermined) {
    stopped({FitStop::NotIdentifiable, "not identifiable (no run made); see identifiability"});
    return r;
  }

  const int runs0 = objective.runs(), hits0 = objective.hits(), failures0 = objective.failures();
  objective.set_budget(objective.visited() + options.max_evaluations);
  if (space.dim() == 0) {
    objective.evaluate({});
    stopped({FitStop::NoFreeParameters, "no free parameters: one evaluation"});
  } else {
    stopped(search());
  }

  if (const auto best =
          prefer_reached(objective.history(), options.rel_tolerance, objective.best())) {
    r.point = best->point;
    r.parameters = ParameterSpace::named(best->point);
    r.unit = best->unit;
    r.strengths = best->strengths;
    r.residuals = best->residuals;
    r.cost = best->cost;
    r.converged = within_tolerance(*best, options.rel_tolerance);
    if (options.sensitivity && space.dim() > 0) {
      objective.set_budget(-1);  // the sensitivity is extra to the search budget
      add_sensitivity(r, objective, options);
    }
  } else {
    r.stop_reason += " (no forward run succeeded)";
  }
  r.history = objective.history();
  r.evaluations = objective.runs() - runs0;
  r.cache_hits = objective.hits() - hits0;
  r.failures = objective.failures() - failures0;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace

FitResult fit(Objective& objective, const FitOptions& options) {
  return fit_with(objective, options, [&] {
    switch (options.method) {
      case Method::CeresLm:
        return run_ceres_lm(objective, options);
      case Method::CeresSurrogate:
        return run_ceres_surrogate(objective, options);
      default:  // validate() let through only fit()'s methods: the rest are NLopt's
        return run_nlopt(objective, options);
    }
  });
}

FitResult sensitivity_at_start(Objective& objective, const FitOptions& options) {
  FitOptions one = options;
  one.max_evaluations = 1;
  return fit_with(objective, one, [&] {
    objective.evaluate(objective.space().initial_unit());
    return Stop(FitStop::StartOnly, "the start point, no search");
  });
}

}  // namespace cal
