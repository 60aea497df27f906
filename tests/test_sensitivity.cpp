// The sensitivity's stencils (calibrate/solvers/sensitivity.h): where the scaling law applies the
// sigma_n^b column is the law's (no run) and only the shape parameter is differenced. Checked on
// an analytic model homogeneous of degree one in sigma_n^b, where the central difference of the
// law's column is known in closed form, and on the small lattice scenes, where the kernel holds
// the law only approximately; the run counts of both stencils; when the law's stencil is chosen.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <string_view>

#include "calibrate/problem/objective.h"
#include "calibrate/solvers/fit.h"
#include "calibrate/solvers/sensitivity.h"
#include "calibrate/workflow/calibration_config.h"
#include "io/config.h"
#include "small_scenes.h"

namespace {

using cal::Objective;
using cal::ParameterSpace;
using cal::Point;
using cal::SensitivityStencil;
using cal::Stencil;
using cal::Strengths;
using cal::Targets;

// sigma_c = sn (3.2 + 13 mu_b) (0.6 + 0.4 alpha / (0.5 + alpha)), sigma_f = 2 sn (0.8 + 0.2
// exp(-alpha)): homogeneous of degree one in sn = sigma_n^b at fixed (alpha, mu_b), as the law
// says the DEM is (docs/model.md 9).
Strengths homogeneous(const Point& p) {
  Strengths s;
  s.ok = true;
  s.sigma_c_MPa = p.sigma_n_MPa * (3.2 + 13 * p.mu_b) * (0.6 + 0.4 * p.alpha() / (0.5 + p.alpha()));
  s.sigma_f_MPa = 2.0 * p.sigma_n_MPa * (0.8 + 0.2 * std::exp(-p.alpha()));
  return s;
}

// sigma_n^b on a log scale over [0.1, 2] MPa, mu_b over [0, 0.3], alpha fixed at 1.
ParameterSpace sn_and_mu() {
  return ParameterSpace({{cal::Param::SigmaN, 0.1, 2.0, 0.3, true, false, 0},
                         {cal::Param::Alpha, 0, 0, 0, false, true, 1.0},
                         {cal::Param::MuB, 0.0, 0.3, 0.25, false, false, 0}});
}

// Targets 4 % and 3 % off the model at (0.74 MPa, alpha 1, mu_b 0.1), so that (1 + e_i) is not 1.
Targets off_targets() {
  const Strengths s = homogeneous({0.74, 0.74, 0.1});
  Targets t;
  t.sigma_c_MPa = s.sigma_c_MPa / 1.04;
  t.sigma_f_MPa = s.sigma_f_MPa / 0.97;
  return t;
}

struct Counted {
  std::atomic<int> calls{0};
  cal::Forward forward() {
    return [this](const Point& p, bool, bool) {
      ++calls;
      return homogeneous(p);
    };
  }
};

TEST(ScalingLawColumn, IsTheExactDerivativeOfAHomogeneousModel) {
  Counted model;
  Objective obj(model.forward(), sn_and_mu(), off_targets());
  const ParameterSpace& space = obj.space();
  const std::vector<double> u = space.to_unit(Point{0.74, 0.74, 0.1});
  constexpr double h = 0.03;
  const Stencil central = cal::central_difference(obj, u, h, 1);
  const Stencil law = cal::sensitivity_stencil(obj, SensitivityStencil::ScalingLaw, u, h, 1);
  ASSERT_TRUE(central.ok && law.ok);
  // The shape column: the same points, the same numbers.
  EXPECT_EQ(law.jacobian.col(1), central.jacobian.col(1));
  // sigma_n^b = L (U / L)^u, so a strength residual r = S / T - 1 is (1 + r0) exp(a (u - u0))
  // with a = log(U / L): its derivative at u0 is (1 + r0) a, the law's column, and the
  // central difference of step h is that times sinh(a h) / (a h), exactly.
  const double a = std::log(20.0), x = a * h;
  for (int i = 0; i < 2; ++i) {
    const double r0 = law.center.residuals[i];
    EXPECT_NEAR(law.jacobian(i, 0), (1 + r0) * a, 1e-12 * a) << i;
    EXPECT_NEAR(central.jacobian(i, 0), law.jacobian(i, 0) * std::sinh(x) / x,
                1e-9 * law.jacobian(i, 0))
        << i;
  }
  EXPECT_NEAR(law.center.residuals[0], 0.04, 1e-12);  // the targets are off as intended
}

TEST(ScalingLawColumn, RatioRowIsZeroAndALinearScaleIsHonoured) {
  // sigma_n^b on a linear scale: d log sigma_n^b / du = (U - L) / sigma_n^b.
  const ParameterSpace linear({{cal::Param::SigmaN, 0.1, 2.0, 0.3, false, false, 0},
                               {cal::Param::MuB, 0.0, 0.3, 0.25, false, false, 0}});
  Targets t;
  t.sigma_c_MPa = 2.0;
  t.ratio = 2.5;
  t.w_c = 2.0;
  const std::vector<double> u = linear.to_unit(Point{0.5, 0.25, 0.1});
  const Eigen::VectorXd col = cal::scaling_law_column(linear, t, u, {0.2, -0.1});
  ASSERT_EQ(col.size(), 2);
  // w (S / T - 1) = 0.2 with w = 2: S / T = 1.1, so d r / du = w (S / T) (U - L) / sn.
  EXPECT_NEAR(col(0), 2.0 * 1.1 * 1.9 / 0.5, 1e-12);
  EXPECT_EQ(col(1), 0.0);  // the ratio does not depend on sigma_n^b
}

TEST(ScalingLawStencil, CostsTwoRunsWhereTheCentralCostsFour) {
  for (const SensitivityStencil st :
       {SensitivityStencil::Central, SensitivityStencil::ScalingLaw}) {
    Counted model;
    Objective obj(model.forward(), sn_and_mu(), off_targets());
    const std::vector<double> u = obj.space().to_unit(Point{0.74, 0.74, 0.1});
    obj.evaluate(u);  // the best point, run by the search
    const int before = obj.runs();
    ASSERT_TRUE(cal::sensitivity_stencil(obj, st, u, 0.05, 2).ok);
    EXPECT_EQ(obj.runs() - before, st == SensitivityStencil::Central ? 4 : 2) << to_string(st);
    EXPECT_EQ(model.calls.load(), obj.runs());
  }
}

TEST(ScalingLawStencil, FitReportsItAndRefusesItWhereTheLawDoesNotFix) {
  Counted model;
  Objective obj(model.forward(), sn_and_mu(), off_targets());
  cal::FitOptions o;
  o.stencil = SensitivityStencil::ScalingLaw;
  const cal::FitResult r = cal::sensitivity_at_start(obj, o);
  EXPECT_EQ(r.stencil, SensitivityStencil::ScalingLaw);
  EXPECT_EQ(r.evaluations, 3);  // the start and the mu_b column's two points
  ASSERT_EQ(r.jacobian_physical.rows(), 2);
  // d r_i / d sigma_n^b = (1 + e_i) / sigma_n^b in physical units.
  const double sn = r.point.sigma_n_MPa;
  for (int i = 0; i < 2; ++i)
    EXPECT_NEAR(r.jacobian_physical(i, 0), (1 + r.residuals[i]) / sn, 1e-12 / sn);

  // alpha and mu_b both free: the law fixes the sigma_n^b column only at fixed (alpha, mu_b),
  // and two strengths do not fix three unknowns: the central stencil, and the law's is refused.
  const ParameterSpace three({{cal::Param::SigmaN, 0.1, 2.0, 0.3, true, false, 0},
                              {cal::Param::Alpha, 0.5, 2, 1, false, false, 0},
                              {cal::Param::MuB, 0.0, 0.3, 0.25, false, false, 0}});
  Objective three_obj(model.forward(), three, off_targets());
  o.allow_underdetermined = true;
  EXPECT_THROW(cal::sensitivity_at_start(three_obj, o), std::invalid_argument);
  EXPECT_EQ(three_obj.runs(), 0);
  // Auto takes the central stencil there: the start and 2 points per free parameter.
  o.stencil = SensitivityStencil::Auto;
  const cal::FitResult a = cal::sensitivity_at_start(three_obj, o);
  EXPECT_EQ(a.stencil, SensitivityStencil::Central);
  EXPECT_EQ(a.evaluations, 7);
}

TEST(ScalingLawStencil, ACalibrationAsksForItByName) {
  for (const std::string_view name : cal::kSensitivityStencilNames)
    EXPECT_EQ(cal::to_string(*cal::parse_sensitivity_stencil(name)), name);
  EXPECT_FALSE(cal::parse_sensitivity_stencil("law").has_value());
  // Three free parameters and a confined target: "scaling_law" is refused before any run, with
  // the key named.
  cal::CalibrationConfig c;
  c.sigma_c_MPa = 3.0, c.sigma_f_MPa = 1.3, c.sigma_confined_MPa = 5.0;
  c.fix = cal::Fix::None;
  c.method = cal::Method::Bobyqa;
  c.sensitivity_stencil = SensitivityStencil::ScalingLaw;
  Counted model;
  try {
    cal::run_calibration(c, model.forward(), nullptr);
    ADD_FAILURE() << "scaling_law accepted with three free parameters";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("method.sensitivity_stencil"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(model.calls.load(), 0);
}

TEST(ChooseStencil, TheLawWhereItFixesTheSigmaNColumn) {
  const Targets t = off_targets();
  EXPECT_EQ(cal::choose_stencil(sn_and_mu(), t), SensitivityStencil::ScalingLaw);
  // alpha free, mu_b fixed; and sigma_n^b alone.
  EXPECT_EQ(cal::choose_stencil(ParameterSpace({{cal::Param::SigmaN, 0.1, 2.0, 0.3, true, false, 0},
                                                {cal::Param::Alpha, 0.1, 2, 1, true, false, 0},
                                                {cal::Param::MuB, 0, 0, 0, false, true, 0.1}}),
                                t),
            SensitivityStencil::ScalingLaw);
  EXPECT_EQ(
      cal::choose_stencil(ParameterSpace({{cal::Param::SigmaN, 0.1, 2.0, 0.3, true, false, 0}}), t),
      SensitivityStencil::ScalingLaw);
  // sigma_n^b fixed: no column of the law.
  EXPECT_EQ(cal::choose_stencil(ParameterSpace({{cal::Param::SigmaN, 0, 0, 0, false, true, 0.5},
                                                {cal::Param::MuB, 0.0, 0.3, 0.2, false, false, 0}}),
                                t),
            SensitivityStencil::Central);
  // A fixed sigma_s^b changes alpha with sigma_n^b: the law does not hold along the column.
  EXPECT_EQ(cal::choose_stencil(ParameterSpace({{cal::Param::SigmaN, 0.1, 2.0, 0.3, true, false, 0},
                                                {cal::Param::SigmaS, 0, 0, 0, false, true, 0.4},
                                                {cal::Param::MuB, 0.0, 0.3, 0.2, false, false, 0}}),
                                t),
            SensitivityStencil::Central);
  // A confined prism's strength does not scale with sigma_n^b at a fixed confining pressure.
  Targets confined = t;
  confined.sigma_confined_MPa = 5.0;
  EXPECT_EQ(cal::choose_stencil(sn_and_mu(), confined), SensitivityStencil::Central);
}

// The small lattice scenes: the law's column against the central difference at two points of
// the default calibration space (alpha = 1, sigma_n^b on a log scale over [0.05, 5] MPa). The
// kernel scales the tool speeds with sigma_n^b (docs/model.md 5.7), so the strengths follow
// the law up to the lattice's cascade steps: the central difference over +-5 % of the box
// (sigma_n^b x/ 1.26) agrees within 3 % with what it would be under the exact law (0.7 % at
// most at these two points; a 1 % step of the cascade at one end of the stencil moves it 2 %).
TEST(ScalingLawColumn, AgreesWithTheCentralDifferenceOnTheSmallLattice) {
  cal::CalibrationConfig c;
  c.set = small_scenes::kLattice;
  c.fix = cal::Fix::Alpha;
  c.fix_value = 1.0;
  const cal::DemForward forward = cal::make_forward(c);
  for (const Point p : {Point{0.5, 0.5, 0.25}, Point{0.3, 0.3, 0.1}}) {
    const Strengths s = forward(p, true, true);
    ASSERT_TRUE(s.ok) << s.message;
    c.sigma_c_MPa = s.sigma_c_MPa;
    c.sigma_f_MPa = s.sigma_f_MPa;
    Objective obj(forward.forward(), cal::make_space(c), cal::make_targets(c));
    const std::vector<double> u = obj.space().to_unit(p);
    const Stencil central = cal::central_difference(obj, u, c.fd_step, 2);
    const int runs = obj.runs();
    const Stencil law =
        cal::sensitivity_stencil(obj, SensitivityStencil::ScalingLaw, u, c.fd_step, 2);
    ASSERT_TRUE(central.ok && law.ok);
    EXPECT_EQ(obj.runs(), runs);  // its points are the central stencil's (cache hits)
    EXPECT_EQ(law.jacobian.col(1), central.jacobian.col(1));
    // The central difference of a strength exactly proportional to sigma_n^b (the first test).
    const double x = c.fd_step * std::log(c.sigma_n.upper / c.sigma_n.lower);
    for (int i = 0; i < 2; ++i) {
      const double ratio = central.jacobian(i, 0) / (law.jacobian(i, 0) * std::sinh(x) / x);
      std::printf(
          "[ lattice  ] sigma_n %.2f MPa, mu_b %.2f: %s d r / du central %.5g, law %.5g "
          "(central / the law's central difference %.4f)\n",
          p.sigma_n_MPa, p.mu_b, i == 0 ? "sigma_c" : "sigma_f", central.jacobian(i, 0),
          law.jacobian(i, 0), ratio);
      EXPECT_NEAR(ratio, 1.0, 0.03) << i;
    }
  }
}

}  // namespace
