// The "label  value" lines of the text reports (the run summary, io/result_text.h, and the
// calibration report, calibrate/workflow/calibration_text.h): a line opens with its label padded
// to one column, the values that share it follow as ", label value".
#pragma once

#include <string>
#include <string_view>

namespace io {

class TextLines {
 public:
  // A value on the open line, or on a new line headed by its label when none is open.
  void add(std::string_view label, std::string_view value);
  // Closes the open line: the next value heads a new one.
  void end_line();
  // A line of its own, label in the column (a continuation with an empty label).
  void line(std::string_view label, std::string_view value);
  // Text laid out in lines already (a table, lines of "  label value"), after the open line.
  void block(std::string_view text);
  // The lines, the open one closed.
  std::string str() const { return open_ ? text_ + "\n" : text_; }

  static constexpr int kLabelWidth = 17;

 private:
  std::string text_;
  bool open_ = false;
};

}  // namespace io
