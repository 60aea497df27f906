#include "calibrate/problem/parameters.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <set>
#include <stdexcept>

#include "calibrate/problem/report_text.h"

namespace cal {

double value_of(const Point& p, Param q) {
  switch (q) {
    case Param::SigmaN:
      return p.sigma_n_MPa;
    case Param::SigmaS:
      return p.sigma_s_MPa;
    case Param::Alpha:
      return p.alpha();
    case Param::MuB:
      return p.mu_b;
  }
  return kNaN;
}

double reference_value(Param q) {
  switch (q) {
    case Param::SigmaN:
      return 0.74;
    case Param::SigmaS:
      return 0.37;
    case Param::Alpha:
      return 0.5;
    case Param::MuB:
      return 0.0;
  }
  return kNaN;
}

ParameterSpace::ParameterSpace(std::vector<ParamSpec> specs) : specs_(std::move(specs)) {
  for (int i = 0; i < static_cast<int>(specs_.size()); ++i)
    if (!specs_[i].fixed) free_.push_back(i);
}

void ParameterSpace::validate() const {
  std::set<Param> seen;
  for (const ParamSpec& s : specs_) {
    const std::string where = "parameter '" + to_string(s.param) + "': ";
    if (!seen.insert(s.param).second) throw std::invalid_argument(where + "listed twice");
    // The physical floor of each parameter: strengths and alpha positive, friction non-negative.
    const bool friction = s.param == Param::MuB;
    const double floor = friction ? 0.0 : std::numeric_limits<double>::min();
    if (s.fixed) {
      if (!std::isfinite(s.value) || s.value < floor)
        throw std::invalid_argument(where + "fixed value = " + formatted(s.value, "%.6g") +
                                    " must be finite and " + (friction ? ">= 0" : "> 0"));
      continue;
    }
    if (!std::isfinite(s.lower) || !std::isfinite(s.upper) || !(s.lower < s.upper))
      throw std::invalid_argument(where + "bounds [" + formatted(s.lower, "%.6g") + ", " +
                                  formatted(s.upper, "%.6g") +
                                  "] must be finite with lower < upper");
    if (s.lower < floor)
      throw std::invalid_argument(where + "lower = " + formatted(s.lower, "%.6g") + " must be " +
                                  (friction ? ">= 0" : "> 0"));
    if (s.log_scale && !(s.lower > 0))
      throw std::invalid_argument(
          where + "log scale needs lower > 0 (lower = " + formatted(s.lower, "%.6g") + ")");
    if (!(s.initial >= s.lower && s.initial <= s.upper))
      throw std::invalid_argument(where + "initial = " + formatted(s.initial, "%.6g") +
                                  " is outside [" + formatted(s.lower, "%.6g") + ", " +
                                  formatted(s.upper, "%.6g") + "]");
  }
  // Either defines sigma_s^b; both at once would be two answers to one question.
  if (seen.count(Param::SigmaS) && seen.count(Param::Alpha))
    throw std::invalid_argument("parameters 'sigma_s_MPa' and 'alpha' both given: list only one");
}

std::vector<Param> ParameterSpace::free_params() const {
  std::vector<Param> params;
  for (int i : free_) params.push_back(specs_[i].param);
  return params;
}

std::vector<std::string> ParameterSpace::free_names() const {
  std::vector<std::string> names;
  for (int i : free_) names.push_back(to_string(specs_[i].param));
  return names;
}

bool ParameterSpace::is_free(Param q) const {
  return free_index(q) >= 0;
}

int ParameterSpace::free_index(Param q) const {
  for (int i = 0; i < dim(); ++i)
    if (free_spec(i).param == q) return i;
  return -1;
}

double ParameterSpace::to_physical(int i, double u) const {
  const ParamSpec& s = free_spec(i);
  u = std::clamp(u, 0.0, 1.0);
  // Clamp again: exp(log()) may land an ulp outside the bounds.
  const double v =
      s.log_scale ? s.lower * std::pow(s.upper / s.lower, u) : s.lower + u * (s.upper - s.lower);
  return std::clamp(v, s.lower, s.upper);
}

double ParameterSpace::to_unit(int i, double value) const {
  const ParamSpec& s = free_spec(i);
  const double u = s.log_scale ? std::log(value / s.lower) / std::log(s.upper / s.lower)
                               : (value - s.lower) / (s.upper - s.lower);
  return std::clamp(u, 0.0, 1.0);
}

double ParameterSpace::dphysical_du(int i, double u) const {
  const ParamSpec& s = free_spec(i);
  return s.log_scale ? to_physical(i, u) * std::log(s.upper / s.lower) : s.upper - s.lower;
}

std::vector<double> ParameterSpace::initial_unit() const {
  std::vector<double> u(free_.size());
  for (int i = 0; i < dim(); ++i) u[i] = to_unit(i, free_spec(i).initial);
  return u;
}

std::vector<double> ParameterSpace::clamp(std::vector<double> u) const {
  for (double& x : u) x = std::isnan(x) ? 0.5 : std::clamp(x, 0.0, 1.0);
  return u;
}

std::vector<double> ParameterSpace::to_unit(const Point& p) const {
  std::vector<double> u(free_.size());
  for (int i = 0; i < dim(); ++i) u[i] = to_unit(i, value_of(p, free_spec(i).param));
  return u;
}

Point ParameterSpace::resolve(const std::vector<double>& u) const {
  std::array<std::optional<double>, kParamNames.size()> v;  // by Param
  int k = 0;
  for (const ParamSpec& s : specs_) {
    v[static_cast<std::size_t>(s.param)] = s.fixed ? s.value : to_physical(k, u.at(k));
    if (!s.fixed) ++k;
  }
  auto get = [&](Param q) { return v[static_cast<std::size_t>(q)].value_or(reference_value(q)); };
  Point p;
  p.sigma_n_MPa = get(Param::SigmaN);
  const auto& sigma_s = v[static_cast<std::size_t>(Param::SigmaS)];
  p.sigma_s_MPa = sigma_s ? *sigma_s : get(Param::Alpha) * p.sigma_n_MPa;
  p.mu_b = get(Param::MuB);
  return p;
}

std::map<std::string, double> ParameterSpace::named(const Point& p) {
  std::map<std::string, double> m;
  for (std::size_t i = 0; i < kParamNames.size(); ++i)
    m[std::string(kParamNames[i])] = value_of(p, static_cast<Param>(i));
  return m;
}

}  // namespace cal
