// How a TOML value is named in error messages ("expected a number, got a string"). Header-only
// so that every reader (run files in io/, sweep files in calibrate/, datasets/) says it the same
// way without datasets/ linking io/.
#pragma once

#include <toml++/toml.h>

#include <string>

namespace io {

inline std::string toml_type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a floating-point number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

}  // namespace io
