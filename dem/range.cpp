#include "dem/range.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace dem {

bool Range::contains(double v) const {
  if (has_off && v == off) return true;
  if (!std::isfinite(v)) return false;
  const bool above = lo_field.empty() ? (lo_closed ? v >= lo : v > lo) : true;
  const bool below = hi_field.empty() ? (hi_closed ? v <= hi : v < hi) : true;
  return above && below;
}

Range Range::resolved(double lo_value, double hi_value) const {
  Range r = *this;
  if (!lo_field.empty()) r.lo = lo_value, r.lo_field = {};
  if (!hi_field.empty()) r.hi = hi_value, r.hi_field = {};
  return r;
}

std::string Range::text(const std::function<std::string(std::string_view)>& field_name) const {
  const auto name = [&](std::string_view f) { return field_name ? field_name(f) : std::string(f); };
  const bool lo_inf = lo_field.empty() && std::isinf(lo);
  const bool hi_inf = hi_field.empty() && std::isinf(hi);
  if (lo_inf && hi_inf && !note.empty()) return std::string(note);  // a rule in words
  const std::string l = lo_field.empty() ? number_text(lo) : name(lo_field);
  const std::string h = hi_field.empty() ? number_text(hi) : name(hi_field);
  std::string s;
  if (has_off) s = number_text(off) + " (off) or ";
  if (hi_inf)
    s += (lo_closed ? ">= " : "> ") + l;
  else if (lo_inf)
    s += (hi_closed ? "<= " : "< ") + h;
  else
    s += (lo_closed ? "[" : "(") + l + ", " + h + (hi_closed ? "]" : ")");
  if (!unit.empty()) s += " " + std::string(unit);
  if (!note.empty()) s += " (" + std::string(note) + ")";
  return s;
}

std::string shortest(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string number_text(double v) {
  if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 1e15) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  return shortest(v);
}

}  // namespace dem
