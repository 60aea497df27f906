#include "calibrate/solvers/ceres_fit.h"

#include <ceres/ceres.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace cal {

namespace {

bool done(const Objective& objective, double tol) {
  const auto best = objective.best();
  return best && within_tolerance(*best, tol);
}

class DifferencedResiduals : public ceres::CostFunction {
 public:
  DifferencedResiduals(Objective& objective, const FitOptions& options)
      : objective_(objective), options_(options) {
    set_num_residuals(objective.targets().count());
    mutable_parameter_block_sizes()->push_back(objective.space().dim());
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int k = objective_.space().dim();
    const int m = num_residuals();
    const std::vector<double> u(parameters[0], parameters[0] + k);
    try {
      const Evaluation center = objective_.evaluate(u);
      if (!center.ok) return false;  // rejected point: Ceres shrinks the trust region
      if (residuals) std::copy(center.residuals.begin(), center.residuals.end(), residuals);
      if (!jacobians || !jacobians[0]) return true;
      double* J = jacobians[0];  // row-major m x k
      // At a point that meets the tolerance the callback ends the solve right after this
      // Jacobian (Ceres evaluates it before the callbacks run): do not spend 2k runs on it.
      if (within_tolerance(center, options_.rel_tolerance)) {
        std::fill(J, J + m * k, 0.0);
        return true;
      }
      const Stencil s = central_difference(objective_, u, options_.fd_step, options_.threads);
      if (!s.ok) return false;
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(J, m, k) =
          s.jacobian;
      return true;
    } catch (const BudgetExhausted&) {
      return false;  // the callback sees remaining() == 0 and ends the solve
    }
  }

 private:
  Objective& objective_;
  const FitOptions& options_;
};

class StopWhenDone : public ceres::IterationCallback {
 public:
  StopWhenDone(const Objective& objective, double tol) : objective_(objective), tol_(tol) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    if (done(objective_, tol_) || objective_.remaining() == 0)
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const Objective& objective_;
  double tol_;
};

// The surrogate's residuals r(u_c + d) ~ r_c + J d, for Ceres to minimise over the step d.
class LinearModel : public ceres::CostFunction {
 public:
  LinearModel(Eigen::VectorXd r, Eigen::MatrixXd J) : r_(std::move(r)), J_(std::move(J)) {
    set_num_residuals(static_cast<int>(r_.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(J_.cols()));
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const auto d = Eigen::Map<const Eigen::VectorXd>(parameters[0], J_.cols());
    Eigen::Map<Eigen::VectorXd>(residuals, r_.size()) = r_ + J_ * d;
    if (jacobians && jacobians[0])
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          jacobians[0], J_.rows(), J_.cols()) = J_;
    return true;
  }

 private:
  Eigen::VectorXd r_;
  Eigen::MatrixXd J_;
};

// The bounded Gauss-Newton step of the surrogate: min |r + J d| over lo <= d <= hi.
Eigen::VectorXd model_step(const Eigen::VectorXd& r, const Eigen::MatrixXd& J,
                           const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
  const int k = static_cast<int>(J.cols());
  Eigen::VectorXd d = Eigen::VectorXd::Zero(k);
  ceres::Problem problem;
  problem.AddResidualBlock(new LinearModel(r, J), nullptr, d.data());
  for (int j = 0; j < k; ++j) {
    problem.SetParameterLowerBound(d.data(), j, lo(j));
    problem.SetParameterUpperBound(d.data(), j, hi(j));
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.logging_type = ceres::SILENT;
  so.max_num_iterations = 50;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  return d;
}

Eigen::VectorXd as_vector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<int>(v.size()));
}

}  // namespace

Stop run_ceres_lm(Objective& objective, const FitOptions& options) {
  const int k = objective.space().dim();
  std::vector<double> u = objective.space().initial_unit();

  ceres::Problem problem;
  problem.AddResidualBlock(new DifferencedResiduals(objective, options), nullptr, u.data());
  for (int j = 0; j < k; ++j) {
    problem.SetParameterLowerBound(u.data(), j, 0.0);
    problem.SetParameterUpperBound(u.data(), j, 1.0);
  }

  StopWhenDone stop(objective, options.rel_tolerance);
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.max_evaluations;  // the objective's budget binds first
  so.function_tolerance = 1e-10;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-6;  // relative, in the unit box: far below any DEM jump
  so.num_threads = 1;             // parallelism is ours, in the stencil batch
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.callbacks.push_back(&stop);
  std::string error;
  if (!so.IsValid(&error)) return {FitStop::Other, "ceres: invalid options: " + error};

  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (done(objective, options.rel_tolerance)) return Stop(FitStop::Converged);
  if (objective.remaining() == 0) return Stop(FitStop::MaxEvaluations);
  return {summary.termination_type == ceres::CONVERGENCE ? FitStop::Stalled : FitStop::Other,
          "ceres: " + summary.message};
}

namespace {

// The ok points near the centre (max norm within reach) as rows d_i = u_i - u_c of D and
// r_i - r_c of Y; poised: enough of them spanning a thick enough slab to fit J; thin: the
// direction they span least (with fewer than k points, one they leave out).
struct Neighbourhood {
  Eigen::MatrixXd D, Y;
  bool poised = false;
  Eigen::VectorXd thin;
};

Neighbourhood neighbourhood(Objective& objective, const Evaluation& center, double reach) {
  const int k = objective.space().dim();
  const Eigen::VectorXd uc = as_vector(center.unit), rc = as_vector(center.residuals);
  std::vector<Eigen::VectorXd> D, Y;
  for (const Evaluation& e : objective.history()) {
    if (!e.ok || e.point == center.point) continue;
    const Eigen::VectorXd d = as_vector(e.unit) - uc;
    // (the slack keeps a design point exactly 2 radii away despite rounding)
    if (d.lpNorm<Eigen::Infinity>() <= reach * (1 + 1e-9))
      D.push_back(d), Y.push_back(as_vector(e.residuals) - rc);
  }
  Neighbourhood n;
  n.D.resize(D.size(), k);
  n.Y.resize(Y.size(), rc.size());
  for (size_t i = 0; i < D.size(); ++i)
    n.D.row(i) = D[i].transpose(), n.Y.row(i) = Y[i].transpose();
  n.thin = Eigen::VectorXd::Unit(k, 0);
  if (!D.empty()) {
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(n.D / reach, Eigen::ComputeFullV);
    n.poised = static_cast<int>(D.size()) >= k && svd.singularValues()(k - 1) >= 0.1;
    n.thin = svd.matrixV().col(k - 1);
  }
  return n;
}

// A point one radius along the thin direction (the other way when the box clamps it back).
void add_poising_point(Objective& objective, Evaluation& center, double& radius,
                       const Eigen::VectorXd& thin) {
  const int k = objective.space().dim();
  const Eigen::VectorXd uc = as_vector(center.unit);
  std::vector<double> p(k);
  for (int j = 0; j < k; ++j) p[j] = uc(j) + radius * thin(j);
  if (objective.space().clamp(p) == center.unit)
    for (int j = 0; j < k; ++j) p[j] = uc(j) - radius * thin(j);
  // A failed point, or one known already (no new information): look closer.
  const int known = objective.visited();
  const Evaluation e = objective.evaluate(p);
  if (!e.ok || objective.visited() == known) radius *= 0.5;
  if (e.ok && e.cost < center.cost) center = e;  // the centre is the best point
}

// The step: LM (Ceres) on the surrogate J inside the trust region and the box, run, and the
// radius updated by the ratio of actual to predicted reduction.
void surrogate_step(Objective& objective, Evaluation& center, double& radius,
                    const Eigen::MatrixXd& J) {
  const int k = objective.space().dim();
  const Eigen::VectorXd uc = as_vector(center.unit), rc = as_vector(center.residuals);
  Eigen::VectorXd lo(k), hi(k);
  for (int j = 0; j < k; ++j)
    lo(j) = std::max(-radius, -uc(j)), hi(j) = std::min(radius, 1 - uc(j));
  const Eigen::VectorXd d = model_step(rc, J, lo, hi);
  const double predicted = 0.5 * rc.squaredNorm() - 0.5 * (rc + J * d).squaredNorm();
  if (!(predicted > 1e-12 * (1 + center.cost))) {
    radius *= 0.5;  // the model sees no way down here: look closer (no run)
    return;
  }
  std::vector<double> next(k);
  for (int j = 0; j < k; ++j) next[j] = uc(j) + d(j);
  const Evaluation e = objective.evaluate(next);
  if (!e.ok) {
    radius *= 0.5;  // rejected point: the model's region was too wide
    return;
  }
  const double rho = (center.cost - e.cost) / predicted;
  if (e.cost < center.cost) center = e;
  if (rho < 0.25)
    radius *= 0.5;
  else if (rho > 0.75 && d.lpNorm<Eigen::Infinity>() > 0.9 * radius)
    radius = std::min(2 * radius, 0.5);
}

}  // namespace

// A derivative-free Gauss-Newton trust region (in the spirit of DFO-GN, Cartis & Roberts
// 2019): the residuals' Jacobian is a least-squares fit to the evaluations near the centre,
// not a fresh difference stencil, so an iteration costs one forward run instead of 2k + 1.
// The fit draws on a neighbourhood at least fd_step wide, so it sees the trend through the
// DEM's jumps rather than the jumps.
Stop run_ceres_surrogate(Objective& objective, const FitOptions& options) {
  const int k = objective.space().dim();
  const double tol = options.rel_tolerance;
  // Below this the model's points would be closer than the jumps it must see through.
  const double min_radius = 0.25 * options.fd_step;
  double radius = options.initial_step;  // trust region half-width (max norm), unit box
  try {
    Evaluation center = objective.evaluate(objective.space().initial_unit());
    if (!center.ok)
      return {FitStop::Other, "surrogate: the start point failed: " + center.strengths.message};
    // First design: the centre and one step along each axis (inward at an upper bound).
    std::vector<std::vector<double>> design;
    for (int j = 0; j < k; ++j) {
      design.push_back(center.unit);
      const double u = center.unit[j];
      design.back()[j] = u + radius <= 1 ? u + radius : u - radius;
    }
    objective.evaluate_batch(design, options.threads);

    // Every pass runs at most one point or halves the radius; the budget ends it, and this
    // guard would end a loop on cached points.
    for (int pass = 0; pass < 10 * options.max_evaluations; ++pass) {
      if (done(objective, tol)) return Stop(FitStop::Converged);
      if (radius < min_radius)
        return {FitStop::Stalled, "surrogate: trust region below the jump scale"};
      // Fit J to the ok points within the model neighbourhood: r_i - r_c = J d_i, the centre
      // interpolated exactly; if they are not poised, add one along the thinnest direction.
      const Neighbourhood n =
          neighbourhood(objective, center, std::max(2 * radius, options.fd_step));
      if (!n.poised) {
        add_poising_point(objective, center, radius, n.thin);
        continue;
      }
      const Eigen::MatrixXd J = n.D.colPivHouseholderQr().solve(n.Y).transpose();  // m x k
      surrogate_step(objective, center, radius, J);
    }
    return {FitStop::Stalled, "surrogate: no progress"};
  } catch (const BudgetExhausted&) {
    return Stop(done(objective, tol) ? FitStop::Converged : FitStop::MaxEvaluations);
  }
}

}  // namespace cal
