// One string escaping for the text icedem writes: a TOML basic string and a JSON string take the
// same escapes (\" \\ \n \t \r and \uXXXX for the other control characters), so run files,
// calibration files and --json output quote text the same way.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

namespace io {

inline std::string quoted(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

}  // namespace io
