// Small helpers of the text reports and result documents of calibrate/.
#pragma once

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <string>

namespace cal {

// v in the printf format f (one conversion of a double): the one number format of calibrate/'s
// messages and reports.
inline std::string formatted(double v, const char* f = "%.4g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// formatted(v, f); `missing` when v is not finite (a value not measured: "-" in a table).
inline std::string shown(double v, const char* f = "%.4g", const char* missing = "-") {
  return std::isfinite(v) ? formatted(v, f) : std::string(missing);
}

// A CSV or report cell at six digits: empty when the value was not measured.
inline std::string cell(double v, const char* f = "%.6g") {
  return shown(v, f, "");
}

// printf onto the end of s.
[[gnu::format(printf, 2, 3)]] inline void appendf(std::string& s, const char* f, ...) {
  va_list args, copy;
  va_start(args, f);
  va_copy(copy, args);
  const int n = std::vsnprintf(nullptr, 0, f, copy);
  va_end(copy);
  if (n > 0) {
    const size_t at = s.size();
    s.resize(at + n + 1);
    std::vsnprintf(s.data() + at, n + 1, f, args);
    s.resize(at + n);
  }
  va_end(args);
}

}  // namespace cal
