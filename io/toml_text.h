// How a TOML value is named in error messages ("expected a number, got a string"). Header-only
// so that every reader (run files in io/, sweep files in calibrate/, datasets/) says it the same
// way without datasets/ linking io/.
#pragma once

#include <toml++/toml.h>

#include <optional>
#include <string>
#include <string_view>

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

// Where a TOML document holds a byte >= 0x80 outside a string or a comment (line, column, from
// 1), if anywhere. TOML allows non-ASCII text only there, and toml++ 3.3 reaches undefined
// behaviour (TOML_UNREACHABLE) on some such bytes (upstream #190, #295; found by fuzz/), so every
// reader refuses them with this position before the parser sees them.
struct TextPosition {
  int line = 1, column = 1;
};
inline std::optional<TextPosition> non_ascii_outside_strings(std::string_view text) {
  enum class In { Code, Comment, Basic, Literal, MultiBasic, MultiLiteral } in = In::Code;
  TextPosition at;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    const auto starts = [&](std::string_view s) { return text.substr(i, s.size()) == s; };
    switch (in) {
      case In::Code:
        if (static_cast<unsigned char>(c) >= 0x80) return at;
        if (c == '#')
          in = In::Comment;
        else if (starts("\"\"\""))
          in = In::MultiBasic, i += 2, at.column += 2;
        else if (starts("'''"))
          in = In::MultiLiteral, i += 2, at.column += 2;
        else if (c == '"')
          in = In::Basic;
        else if (c == '\'')
          in = In::Literal;
        break;
      case In::Comment:
        if (c == '\n') in = In::Code;
        break;
      case In::Basic:
        if (c == '\\' && i + 1 < text.size() && text[i + 1] != '\n')
          ++i, ++at.column;
        else if (c == '"' || c == '\n')
          in = In::Code;  // an unterminated string is the parser's error
        break;
      case In::Literal:
        if (c == '\'' || c == '\n') in = In::Code;
        break;
      case In::MultiBasic:
        if (c == '\\' && i + 1 < text.size())
          ++i, ++at.column;
        else if (starts("\"\"\""))
          in = In::Code, i += 2, at.column += 2;
        break;
      case In::MultiLiteral:
        if (starts("'''")) in = In::Code, i += 2, at.column += 2;
        break;
    }
    if (text[i] == '\n') {
      ++at.line;
      at.column = 1;
    } else {
      ++at.column;
    }
  }
  return std::nullopt;
}

}  // namespace io
