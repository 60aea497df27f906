// The objective's knowledge of its own noise (calibrate/problem/objective.h): the standard errors
// of an ensemble's means carried into the residuals, and the stop rule that does not chase them.
#include <algorithm>
#include <cmath>

#include "calibrate/problem/objective.h"

namespace cal {

std::vector<double> residual_noise(const Targets& t, const Strengths& s) {
  // r = w (a / t - 1): an error of the mean da moves r by w da / t. Unknown sem: 0 (exact).
  auto two_sem = [](double sem, double scale) {
    return std::isfinite(sem) && sem > 0 ? 2 * sem * scale : 0.0;
  };
  std::vector<double> n;
  if (t.sigma_c_MPa) n.push_back(two_sem(s.sigma_c_sem_MPa, t.w_c / *t.sigma_c_MPa));
  if (t.sigma_f_MPa) n.push_back(two_sem(s.sigma_f_sem_MPa, t.w_f / *t.sigma_f_MPa));
  if (t.ratio) {
    // The two tests' samples are packed apart: their errors add in quadrature.
    const double rc = std::isfinite(s.sigma_c_sem_MPa) ? s.sigma_c_sem_MPa / s.sigma_c_MPa : 0;
    const double rf = std::isfinite(s.sigma_f_sem_MPa) ? s.sigma_f_sem_MPa / s.sigma_f_MPa : 0;
    const double q = s.sigma_c_MPa / s.sigma_f_MPa / *t.ratio;
    n.push_back(two_sem(std::hypot(rc, rf), t.w_ratio * (std::isfinite(q) ? q : 0)));
  }
  if (t.sigma_confined_MPa)
    n.push_back(two_sem(s.sigma_confined_sem_MPa, t.w_confined / *t.sigma_confined_MPa));
  return n;
}

bool within_tolerance(const Evaluation& e, double tol) {
  if (e.residuals.empty()) return false;
  for (std::size_t i = 0; i < e.residuals.size(); ++i) {
    const double noise = i < e.noise.size() ? e.noise[i] : 0.0;
    if (!(std::abs(e.residuals[i]) < std::max(tol, noise))) return false;
  }
  return true;
}

bool step_below_noise(const Stencil& s, double span) {
  const std::vector<double>& noise = s.center.noise;
  if (noise.empty() || s.jacobian.size() == 0) return false;
  for (const int j : s.columns) {
    bool resolved = false;
    for (int i = 0; i < s.jacobian.rows() && i < static_cast<int>(noise.size()); ++i)
      resolved = resolved || std::abs(s.jacobian(i, j) * span) > noise[static_cast<std::size_t>(i)];
    if (!resolved) return true;
  }
  return false;
}

std::optional<Evaluation> prefer_reached(const std::vector<Evaluation>& visited, double tol,
                                         std::optional<Evaluation> best) {
  std::optional<Evaluation> reached;
  for (const Evaluation& e : visited)
    if (e.ok && within_tolerance(e, tol) && (!reached || e.cost < reached->cost)) reached = e;
  return reached ? reached : best;
}

}  // namespace cal
