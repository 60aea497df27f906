#include "calibrate/solvers/sensitivity.h"

#include <stdexcept>

namespace cal {

std::string to_string(SensitivityStencil s) {
  return std::string(kSensitivityStencilNames.at(static_cast<std::size_t>(s)));
}

std::optional<SensitivityStencil> parse_sensitivity_stencil(std::string_view name) {
  for (std::size_t i = 0; i < kSensitivityStencilNames.size(); ++i)
    if (kSensitivityStencilNames[i] == name) return static_cast<SensitivityStencil>(i);
  return std::nullopt;
}

SensitivityStencil choose_stencil(const ParameterSpace& space, const Targets& targets) {
  if (!space.is_free(Param::SigmaN) || targets.sigma_confined_MPa)
    return SensitivityStencil::Central;
  int shapes = 0;
  for (const ParamSpec& p : space.specs()) {
    if (p.param == Param::SigmaS) return SensitivityStencil::Central;  // not tied through alpha
    if (!p.fixed && (p.param == Param::Alpha || p.param == Param::MuB)) ++shapes;
  }
  return shapes <= 1 ? SensitivityStencil::ScalingLaw : SensitivityStencil::Central;
}

// The law's column. A strength residual is r_i = w_i (S_i / T_i - 1) (calibrate/problem/
// objective.h), and at fixed (alpha, mu_b) S_i = sigma_n^b phi_i(alpha, mu_b) (docs/model.md 9),
// so d S_i / d sigma_n^b = S_i / sigma_n^b and
//
//   d r_i / d u = w_i (S_i / T_i) d log sigma_n^b / du = (r_i + w_i) d log sigma_n^b / du,
//
// i.e. (1 + e_i) d log sigma_n^b / du for the unweighted relative error e_i. The unit box maps
// sigma_n^b = L (U / L)^u on a log scale, where d log sigma_n^b / du = log(U / L) exactly, or
// L + u (U - L), where it is (U - L) / sigma_n^b: both are dphysical_du / sigma_n^b. Moving u
// of sigma_n^b holds the other unit coordinates, so alpha and mu_b stay fixed (sigma_s^b =
// alpha sigma_n^b follows). The ratio S_c / S_f does not depend on sigma_n^b: its entry is 0.
Eigen::VectorXd scaling_law_column(const ParameterSpace& space, const Targets& targets,
                                   const std::vector<double>& u, const std::vector<double>& r) {
  const int i = space.free_index(Param::SigmaN);
  if (i < 0) throw std::invalid_argument("the scaling law's column needs sigma_n_MPa free");
  const double dlog_du = space.dphysical_du(i, u.at(i)) / space.to_physical(i, u.at(i));
  // Whether each residual, in the order of targets.weights(), is a strength (scales) or not.
  std::vector<bool> scales;
  if (targets.sigma_c_MPa) scales.push_back(true);
  if (targets.sigma_f_MPa) scales.push_back(true);
  if (targets.ratio) scales.push_back(false);
  const std::vector<double> w = targets.weights();
  if (targets.sigma_confined_MPa || r.size() != scales.size())
    throw std::invalid_argument(
        "the scaling law's column needs one residual per sigma_c, "
        "sigma_f or ratio target, and no sigma_confined");
  Eigen::VectorXd col(static_cast<Eigen::Index>(r.size()));
  for (std::size_t k = 0; k < r.size(); ++k)
    col(static_cast<Eigen::Index>(k)) = scales[k] ? (r[k] + w[k]) * dlog_du : 0.0;
  return col;
}

Stencil sensitivity_stencil(Objective& objective, SensitivityStencil stencil,
                            const std::vector<double>& u, double h, int threads) {
  const ParameterSpace& space = objective.space();
  if (stencil == SensitivityStencil::Auto) stencil = choose_stencil(space, objective.targets());
  if (stencil == SensitivityStencil::Central) return central_difference(objective, u, h, threads);
  const int i_sn = space.free_index(Param::SigmaN);
  std::vector<int> differenced;
  for (int j = 0; j < space.dim(); ++j)
    if (j != i_sn) differenced.push_back(j);
  Stencil s = central_difference(objective, u, h, threads, differenced);
  if (s.ok)
    s.jacobian.col(i_sn) =
        scaling_law_column(space, objective.targets(), space.clamp(u), s.center.residuals);
  return s;
}

}  // namespace cal
