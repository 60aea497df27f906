// An allowed range as data: numeric bounds (open or closed), an optional extra "off" value, a
// bound given by another field ("[loading_speed, 100] m/s"), or a rule in words. dem's
// validate() raises it inside ParameterError; io restates it in the file's unit and key names.
// The formatting helpers below are shared by every layer, so a number reads the same
// everywhere ("100000", "0.001", "1e-05").
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <string_view>

namespace dem {

struct Range {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  double lo = -kInf, hi = kInf;
  bool lo_closed = false, hi_closed = false;
  bool has_off = false;  // one more allowed value meaning "off" (weibull_modulus = 0)
  double off = 0;
  std::string_view lo_field, hi_field;  // a bound that is another field's value (lo/hi unused)
  std::string_view unit;                // "Pa", "m", ... ("" = dimensionless)
  std::string_view note;                // why, or a rule no interval states; in parentheses

  // The numeric bounds only: a field bound is checked by the caller, who knows the value.
  // NaN and infinities are outside every range (the "off" value aside).
  bool contains(double v) const;
  // The bounds with a field bound replaced by its value.
  Range resolved(double lo_value, double hi_value) const;
  // "[1e6, 1e12] Pa", "0 (off) or [1, 1000]", "(0, length) m", ">= 1", with the note after the
  // interval. field_name maps a bounding field's name (identity by default).
  std::string text(const std::function<std::string(std::string_view)>& field_name = {}) const;

  constexpr Range in(std::string_view u) const {
    Range r = *this;
    r.unit = u;
    return r;
  }
  constexpr Range because(std::string_view n) const {
    Range r = *this;
    r.note = n;
    return r;
  }
};

constexpr Range interval(double lo, double hi, bool lo_closed, bool hi_closed) {
  Range r;
  r.lo = lo, r.hi = hi, r.lo_closed = lo_closed, r.hi_closed = hi_closed;
  return r;
}
constexpr Range gt(double lo) {
  return interval(lo, Range::kInf, false, false);
}
constexpr Range ge(double lo) {
  return interval(lo, Range::kInf, true, false);
}
constexpr Range open(double lo, double hi) {
  return interval(lo, hi, false, false);
}
constexpr Range closed(double lo, double hi) {
  return interval(lo, hi, true, true);
}
constexpr Range closed_open(double lo, double hi) {
  return interval(lo, hi, true, false);
}
constexpr Range open_closed(double lo, double hi) {
  return interval(lo, hi, false, true);
}
constexpr Range off_or(double off, Range r) {
  r.has_off = true;
  r.off = off;
  return r;
}
// A rule that no interval states ("a particle count below 1e6 for the given box").
constexpr Range rule(std::string_view words) {
  Range r;
  r.note = words;
  return r;
}

// Shortest decimal that reads back as v ("0.74", "228.6", "1e-05"; "nan", "inf").
std::string shortest(double v);
// For people: whole numbers in full ("100000", not "1e+05"), others in their shortest form.
std::string number_text(double v);

}  // namespace dem
