#include "io/result_text.h"

#include <cmath>
#include <cstdio>
#include <type_traits>

#include "io/text_lines.h"

namespace io {
namespace {

std::string number(const char* format, double v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// A value in the key's unit as text; "" for one not measured (NaN, empty).
std::string value_text(const FieldText& t, const FieldValue& v) {
  return std::visit(
      [&](const auto& x) -> std::string {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, double>)
          return std::isfinite(x) ? number(t.format, x) : "";
        else if constexpr (std::is_same_v<T, std::int64_t>)
          return std::to_string(x);
        else if constexpr (std::is_same_v<T, std::string>)
          return x;
        else {
          std::string s;
          for (double e : x) s += (s.empty() ? "" : ", ") + number(t.format, e);
          return s;
        }
      },
      v);
}

}  // namespace

std::string_view summary_label(const ResultField& f, const dem::Result& r) {
  const FieldText& t = f.text;
  return shown_in(FieldScene::Bending, r) && !t.bending_label.empty() ? t.bending_label : t.label;
}

std::string summary_value(const ResultField& f, const dem::Result& r) {
  if (!f.text.in_summary() || !shown_in(f.text.scene, r)) return "";
  const std::optional<FieldValue> v = key_value(f, r);
  if (!v) return "";
  const std::string text = value_text(f.text, *v);
  const std::string_view unit = unit_name(f.unit);
  return text.empty() || unit.empty() ? text : text + " " + std::string(unit);
}

std::string result_text(const dem::Result& r) {
  std::string title;
  TextLines lines;
  for (int k = static_cast<int>(SummaryLine::Title); k <= static_cast<int>(SummaryLine::Warning);
       ++k) {
    const auto line = static_cast<SummaryLine>(k);
    for (const ResultField& f : result_fields()) {
      if (f.text.line != line) continue;
      const std::string v = summary_value(f, r);
      if (v.empty()) continue;
      if (line == SummaryLine::Title)
        title += (title.empty() ? "" : ": ") + v;
      else
        lines.add(summary_label(f, r), v);
    }
    lines.end_line();
  }
  return title + "\n" + lines.str();
}

}  // namespace io
