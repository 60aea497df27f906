#include "io/text_lines.h"

#include <algorithm>

namespace io {
namespace {

// A value of several lines (the identifiability verdict) keeps to the value column.
std::string indented(std::string_view value) {
  std::string out;
  for (char c : value) {
    out += c;
    if (c == '\n') out.append(2 + TextLines::kLabelWidth, ' ');
  }
  return out;
}

}  // namespace

void TextLines::line(std::string_view label, std::string_view value) {
  end_line();
  std::string head = "  " + std::string(label);
  // Two spaces at least between a long label and its value.
  head.resize(std::max<std::size_t>(head.size() + 2, 2 + kLabelWidth), ' ');
  text_ += head + indented(value);
  open_ = true;
}

void TextLines::add(std::string_view label, std::string_view value) {
  if (!open_) return line(label, value);
  text_ += ", " + std::string(label) + " " + indented(value);
}

void TextLines::block(std::string_view text) {
  end_line();
  text_ += text;
  if (!text.empty() && text.back() != '\n') text_ += "\n";
}

void TextLines::end_line() {
  if (open_) text_ += "\n";
  open_ = false;
}

}  // namespace io
