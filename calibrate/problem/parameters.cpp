#include "calibrate/problem/parameters.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>

#include "calibrate/problem/report_text.h"

namespace cal {

namespace {

// The value of a named parameter at a full point.
double value_at(const Point& p, const std::string& name) {
  if (name == "sigma_n_MPa") return p.sigma_n_MPa;
  if (name == "sigma_s_MPa") return p.sigma_s_MPa;
  if (name == "alpha") return p.alpha();
  return p.mu_b;
}

}  // namespace

const std::vector<std::string>& known_parameters() {
  static const std::vector<std::string> names = {"sigma_n_MPa", "sigma_s_MPa", "alpha", "mu_b"};
  return names;
}

double reference_value(const std::string& name) {
  if (name == "sigma_n_MPa") return 0.74;
  if (name == "sigma_s_MPa") return 0.37;
  if (name == "alpha") return 0.5;
  if (name == "mu_b") return 0.0;
  return kNaN;
}

ParameterSpace::ParameterSpace(std::vector<ParamSpec> specs) : specs_(std::move(specs)) {
  for (int i = 0; i < static_cast<int>(specs_.size()); ++i)
    if (!specs_[i].fixed) free_.push_back(i);
}

void ParameterSpace::validate() const {
  const auto& known = known_parameters();
  std::set<std::string> seen;
  for (const ParamSpec& s : specs_) {
    const std::string where = "parameter '" + s.name + "': ";
    if (std::find(known.begin(), known.end(), s.name) == known.end())
      throw std::invalid_argument(where +
                                  "unknown name (allowed: sigma_n_MPa, sigma_s_MPa, alpha, mu_b)");
    if (!seen.insert(s.name).second) throw std::invalid_argument(where + "listed twice");
    // The physical floor of each name: strengths and alpha positive, friction non-negative.
    const double floor = s.name == "mu_b" ? 0.0 : std::numeric_limits<double>::min();
    if (s.fixed) {
      if (!std::isfinite(s.value) || s.value < floor)
        throw std::invalid_argument(where + "fixed value = " + formatted(s.value, "%.6g") +
                                    " must be finite and " + (s.name == "mu_b" ? ">= 0" : "> 0"));
      continue;
    }
    if (!std::isfinite(s.lower) || !std::isfinite(s.upper) || !(s.lower < s.upper))
      throw std::invalid_argument(where + "bounds [" + formatted(s.lower, "%.6g") + ", " +
                                  formatted(s.upper, "%.6g") +
                                  "] must be finite with lower < upper");
    if (s.lower < floor)
      throw std::invalid_argument(where + "lower = " + formatted(s.lower, "%.6g") + " must be " +
                                  (s.name == "mu_b" ? ">= 0" : "> 0"));
    if (s.log_scale && !(s.lower > 0))
      throw std::invalid_argument(
          where + "log scale needs lower > 0 (lower = " + formatted(s.lower, "%.6g") + ")");
    if (!(s.initial >= s.lower && s.initial <= s.upper))
      throw std::invalid_argument(where + "initial = " + formatted(s.initial, "%.6g") +
                                  " is outside [" + formatted(s.lower, "%.6g") + ", " +
                                  formatted(s.upper, "%.6g") + "]");
  }
  // Either defines sigma_s^b; both at once would be two answers to one question.
  if (seen.count("sigma_s_MPa") && seen.count("alpha"))
    throw std::invalid_argument("parameters 'sigma_s_MPa' and 'alpha' both given: list only one");
}

std::vector<std::string> ParameterSpace::free_names() const {
  std::vector<std::string> names;
  for (int i : free_) names.push_back(specs_[i].name);
  return names;
}

bool ParameterSpace::is_free(const std::string& name) const {
  for (int i : free_)
    if (specs_[i].name == name) return true;
  return false;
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
  for (int i = 0; i < dim(); ++i) u[i] = to_unit(i, value_at(p, free_spec(i).name));
  return u;
}

Point ParameterSpace::resolve(const std::vector<double>& u) const {
  std::map<std::string, double> v;
  int k = 0;
  for (const ParamSpec& s : specs_) {
    v[s.name] = s.fixed ? s.value : to_physical(k, u.at(k));
    if (!s.fixed) ++k;
  }
  auto get = [&](const char* name) {
    auto it = v.find(name);
    return it != v.end() ? it->second : reference_value(name);
  };
  Point p;
  p.sigma_n_MPa = get("sigma_n_MPa");
  p.sigma_s_MPa = v.count("sigma_s_MPa") ? v["sigma_s_MPa"] : get("alpha") * p.sigma_n_MPa;
  p.mu_b = get("mu_b");
  return p;
}

std::map<std::string, double> ParameterSpace::named(const Point& p) {
  return {{"sigma_n_MPa", p.sigma_n_MPa},
          {"sigma_s_MPa", p.sigma_s_MPa},
          {"alpha", p.alpha()},
          {"mu_b", p.mu_b}};
}

}  // namespace cal
