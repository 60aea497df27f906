// How the sensitivity at a calibration's result is measured (calibrate/solvers/fit.h): by central
// differences in every free parameter, or, where the scaling law applies (docs/model.md 9: at
// fixed alpha and mu_b both strengths are proportional to sigma_n^b), with the sigma_n^b column
// taken from the law and only the shape parameter differenced: 2 forward points, not 4.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "calibrate/problem/objective.h"
#include "calibrate/problem/parameters.h"

namespace cal {

// Central: 2 points per free parameter. ScalingLaw: the sigma_n^b column from the law, central
// differences (2 points each) in the rest. Auto: ScalingLaw where choose_stencil() allows it,
// else Central (a request only: a Jacobian is measured by one of the other two). The name is
// method.sensitivity_stencil's and the JSON's (sensitivity_stencil).
enum class SensitivityStencil { Auto, Central, ScalingLaw };
inline constexpr std::array<std::string_view, 3> kSensitivityStencilNames{"auto", "central",
                                                                          "scaling_law"};
std::string to_string(SensitivityStencil s);
std::optional<SensitivityStencil> parse_sensitivity_stencil(std::string_view name);

// ScalingLaw where the law fixes the sigma_n^b column: sigma_n_MPa free with at most one of
// alpha, mu_b beside it, the shear strength tied to sigma_n^b through alpha (no sigma_s_MPa in
// the space, free or fixed: a fixed sigma_s^b would change alpha with sigma_n^b), and targets
// among sigma_c, sigma_f and their ratio (no sigma_confined: a confining pressure given in MPa
// does not scale with sigma_n^b). Central otherwise.
SensitivityStencil choose_stencil(const ParameterSpace& space, const Targets& targets);

// d r / d u of the sigma_n^b coordinate under the law, at unit point u with residuals r (in the
// order of targets.weights()). Throws std::invalid_argument when sigma_n_MPa is not free.
Eigen::VectorXd scaling_law_column(const ParameterSpace& space, const Targets& targets,
                                   const std::vector<double>& u, const std::vector<double>& r);

// The Jacobian at u by the given stencil (Central: central_difference; ScalingLaw: the law's
// sigma_n^b column, central differences in the other columns, as central_difference's; Auto:
// choose_stencil's).
Stencil sensitivity_stencil(Objective& objective, SensitivityStencil stencil,
                            const std::vector<double>& u, double h, int threads);

}  // namespace cal
