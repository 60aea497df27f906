#include "calibrate/problem/choices.h"

#include <algorithm>

namespace cal {

namespace {
template <class E, std::size_t N>
std::string name_of(E e, const std::array<std::string_view, N>& names) {
  return std::string(names.at(static_cast<std::size_t>(e)));
}
template <class E, std::size_t N>
std::optional<E> value_of(std::string_view name, const std::array<std::string_view, N>& names) {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) return std::nullopt;
  return static_cast<E>(it - names.begin());
}
}  // namespace

std::string to_string(Param p) {
  return name_of(p, kParamNames);
}
std::string to_string(Fix f) {
  return name_of(f, kFixNames);
}
std::string to_string(Method m) {
  return name_of(m, kMethodNames);
}
std::string to_string(StartRule s) {
  return name_of(s, kStartNames);
}
std::string to_string(Verdict v) {
  return name_of(v, kVerdictNames);
}

std::optional<Param> parse_param(std::string_view name) {
  return value_of<Param>(name, kParamNames);
}
std::optional<Fix> parse_fix(std::string_view name) {
  return value_of<Fix>(name, kFixNames);
}
std::optional<Method> parse_method(std::string_view name) {
  return value_of<Method>(name, kMethodNames);
}
std::optional<StartRule> parse_start(std::string_view name) {
  return value_of<StartRule>(name, kStartNames);
}

std::optional<Param> fixed_parameter(Fix f) {
  if (f == Fix::Alpha) return Param::Alpha;
  if (f == Fix::MuB) return Param::MuB;
  return std::nullopt;
}

}  // namespace cal
