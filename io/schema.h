// One schema for every input file: run configurations (io/config.cpp), calibration files
// (calibrate/workflow/calibration_config.cpp), sweep files, pair tables and the Bohai dataset. A
// file kind is a table of Field rows (section, key, member, file unit, allowed range, doc);
// reading, range checks, writing back, the documented example files, the key reference
// (docs/reference.md) and the "unknown key (did you mean ...?)" errors all come from those rows.
// Ranges are dem::Range data: a dem struct's rows take theirs from dem (kDem), so a range is
// written once, and io restates it in the file's unit and key names.
//
// Also the one set of small text helpers every reader uses: TOML quoting, numbers for people,
// wrapped comments, the edit distance behind the suggestions.
#pragma once

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "dem/params.h"
#include "dem/range.h"
#include "io/toml_text.h"

namespace io {

// Bad input: what() is "<file>[:line:column]: <key>: <detail>"; the key is empty for file-level
// errors (cannot open, TOML syntax), where line and column are the parser's. `file` is the path,
// or the source of an override ("--set"); line is 0 when unknown.
struct ConfigError : std::runtime_error {
  ConfigError(std::string file, std::string key, std::string detail, int line = 0, int column = 0);
  std::string file, key, detail;
  int line = 0, column = 0;
};

// ---------------------------------------------------------------------------------------------
// Text helpers.

using dem::number_text;
using dem::shortest;
// A TOML float literal that reads back as exactly v, with ".0" so that it reads as a float.
std::string toml_float(double v);
// A TOML basic string that reads back as s (escapes quotes, backslashes and control bytes).
std::string toml_quote(std::string_view s);
// "# text" lines wrapped before column 100, never inside a list of choices ("a" | "b").
std::string comment(std::string_view text);
std::string join(const std::vector<std::string>& v, std::string_view sep);
// "\"a\" | \"b\"".
std::string names_text(std::span<const std::string_view> names);
// The value as TOML would print it, shortened; for messages.
std::string value_text(const toml::node& n);
// Levenshtein distance, case-insensitive.
size_t edit_distance(std::string_view a, std::string_view b);
// The known names closest to `unknown` (at most 3, all at the best distance, which is at most
// max(2, |unknown| / 3)); a leaf that shortens the known one ("diameter" for "diameter_mm",
// "max_evals" for "max_evaluations") or sits in another section counts as one edit.
std::vector<std::string> suggestions(const std::string& unknown,
                                     const std::vector<std::string>& known);
// Unknown keys, pbrt-style: a key nobody reads is a typo and fails loudly. `known` are the
// dotted keys of a file kind (top-level keys without a dot), `sections` its tables, dotted
// where nested ("parameters", "parameters.alpha"), in file order.
// "unknown key (did you mean run.damping?)", else the keys of its section or the sections.
std::string unknown_key_detail(const std::string& name, const std::vector<std::string>& known,
                               const std::vector<std::string>& sections);
// Throws a ConfigError for every key of t that is not known (one: at its line; several: all
// listed at once). A section given as a value is left to the reader. A table nested in a file
// (a sweep's range table) is checked with its dotted `prefix` ("axes.material.mu_b"), which
// `known` and `sections` carry too.
void reject_unknown_keys(const toml::table& t, const std::string& file,
                         const std::vector<std::string>& known,
                         const std::vector<std::string>& sections, const std::string& prefix = "");
// Where a node came from: its own source path when it differs from `file` (an override from
// "--set"), with the line and column only for the file itself.
ConfigError error_at(const toml::node* n, const std::string& file, const std::string& key,
                     const std::string& detail);

// ---------------------------------------------------------------------------------------------
// Units: SI value = file value x 10^exp10, a decimal shift of the shortest decimal form (not a
// binary multiplication), so "228.6" mm is exactly the double nearest to 0.2286 m.

struct Unit {
  std::string_view name;  // in the file and in messages ("" = dimensionless)
  std::string_view si;    // dem::Range's unit
  int exp10;
};
inline constexpr Unit kOne{"", "", 0};
inline constexpr Unit kMm{"mm", "m", -3};
inline constexpr Unit kMPa{"MPa", "Pa", 6};
inline constexpr Unit kGPa{"GPa", "Pa", 9};
inline constexpr Unit kKgM3{"kg/m^3", "kg/m^3", 0};
inline constexpr Unit kMs{"m/s", "m/s", 0};

double to_si(double file_value, const Unit& u);
// The file value that reads back as exactly si (a neighbouring double where the decimal shift
// is one ulp off; the nearest when none is exact).
double to_file(double si, const Unit& u);
// An SI range in the file's unit.
dem::Range to_file(const dem::Range& si, const Unit& u);

// ---------------------------------------------------------------------------------------------
// Field rows.

using dem::closed;
using dem::closed_open;
using dem::ge;
using dem::gt;
using dem::off_or;
using dem::open;
using dem::open_closed;

// Ice strengths and their ratio as measured, for calibration targets, pair tables and datasets:
// a few decades around the Bohai values (sigma_c 2.56, sigma_f 1.08 MPa).
inline constexpr dem::Range kIceStrengthMPa = closed(1e-3, 1e3).in("MPa");
inline constexpr dem::Range kStrengthRatio = closed(0.01, 100);
// Elastic moduli of ice as measured, for calibration targets: sea ice lies at 1-10 GPa.
inline constexpr dem::Range kIceModulusGPa = closed(1e-2, 1e2).in("GPa");

// A key's allowed values in the file's unit, or kDem: the range dem validates for the member
// (dem::range_of), converted to the file's unit.
struct KeyRange {
  dem::Range range;
  bool from_dem = false;
  constexpr KeyRange() = default;
  constexpr KeyRange(dem::Range r) : range(r) {}
};
inline constexpr KeyRange kAny{};
inline constexpr KeyRange kDem = [] {
  KeyRange k;
  k.from_dem = true;
  return k;
}();

// An enum member: its names in enum order (name i is the enumerator with value i).
template <class S>
struct Choice {
  std::span<const std::string_view> names;
  int (*get)(const S&);
  void (*set)(S&, int);
};

template <class>
struct MemberOf;
template <class S, class T>
struct MemberOf<T S::*> {
  using Owner = S;
  using Type = T;
};

template <auto M>
constexpr auto choice(std::span<const std::string_view> names) {
  using S = typename MemberOf<decltype(M)>::Owner;
  using E = typename MemberOf<decltype(M)>::Type;
  static_assert(std::is_enum_v<E>);
  return Choice<S>{names, [](const S& s) { return static_cast<int>(s.*M); },
                   [](S& s, int i) { s.*M = static_cast<E>(i); }};
}

// A member of a member (calibration: parameters.alpha.lower is CalibrationConfig::alpha.lower).
template <class S, class T>
struct Path {
  T& (*get)(S&);
};
template <auto Outer, auto Inner>
constexpr auto path() {
  using S = typename MemberOf<decltype(Outer)>::Owner;
  using T = typename MemberOf<decltype(Inner)>::Type;
  return Path<S, T>{[](S& s) -> T& { return (s.*Outer).*Inner; }};
}

template <class S>
using Member =
    std::variant<double S::*, bool S::*, std::int32_t S::*, std::int64_t S::*, std::uint64_t S::*,
                 Choice<S>, std::string S::*, std::vector<double> S::*,
                 std::vector<std::string> S::*, Path<S, double>, Path<S, bool>>;

template <class S>
struct Field {
  std::string_view section;  // TOML table ("material"; "parameters.alpha" for a nested one)
  std::string_view key;      // TOML key, carrying the unit where it is not SI
  Member<S> member;
  Unit unit;                  // file unit
  KeyRange range;             // allowed values (each element of an array), file unit
  std::string_view doc = {};  // one line, written as the comment above the key
  std::string_view dem_name =
      {};  // the member's name, as dem::ParameterError::field reports it ("": none)
  std::span<const std::string_view> names = {};  // a string member's allowed values (empty: any)
};

template <class S>
std::string dotted(const Field<S>& f) {
  if (f.section.empty()) return std::string(f.key);  // a table's column, a top-level key
  return std::string(f.section) + "." + std::string(f.key);
}

template <class S>
constexpr bool kDemStruct =
    std::is_same_v<S, dem::Material> || std::is_same_v<S, dem::CompressionScene> ||
    std::is_same_v<S, dem::BendingScene> || std::is_same_v<S, dem::RunOptions>;

// The key's range in file units, a bounding field named by its key ("(0, length_mm) mm").
template <class S>
dem::Range key_range(const Field<S>& f) {
  dem::Range r = f.range.range;
  if constexpr (kDemStruct<S>) {
    if (f.range.from_dem) {
      const dem::Range* d = dem::range_of<S>(f.dem_name);
      return d ? to_file(*d, f.unit) : dem::Range{};
    }
  }
  r.unit = f.unit.name;
  return r;
}

// A range's text in file units with a bounding dem field named by its key in `fields`.
template <class S>
using Fields = std::type_identity_t<std::span<const Field<S>>>;

template <class S>
std::string range_text(const dem::Range& r, std::span<const Field<S>> fields) {
  return r.text([&](std::string_view dem_name) {
    for (const auto& g : fields)
      if (g.dem_name == dem_name) return std::string(g.key);
    return std::string(dem_name);
  });
}

// "true | false", the choices, or the range.
template <class S>
std::string allowed_text(const Field<S>& f, Fields<S> fields) {
  return std::visit(
      [&](const auto& m) -> std::string {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, bool S::*> || std::is_same_v<T, Path<S, bool>>)
          return "true | false";
        else if constexpr (std::is_same_v<T, Choice<S>>)
          return names_text(m.names);
        else if constexpr (std::is_same_v<T, std::string S::*> ||
                           std::is_same_v<T, std::vector<std::string> S::*>)
          return f.names.empty() ? "" : names_text(f.names);  // "": any text
        else
          return (std::is_same_v<T, std::vector<double> S::*> ? "each in " : "") +
                 range_text(key_range(f), fields);
      },
      f.member);
}

// ---------------------------------------------------------------------------------------------
// Reading.

// The node at section.key (section may be dotted), or nullptr.
const toml::node* find(const toml::table& t, std::string_view section, std::string_view key);

ConfigError range_error(const toml::node* n, const std::string& file, const std::string& key,
                        const std::string& value, const std::string& range);

namespace detail {
template <class S, class T>
T& ref(S& s, T S::*m) {
  return s.*m;
}
template <class S, class T>
const T& ref(const S& s, T S::*m) {
  return s.*m;
}
template <class S, class T>
T& ref(S& s, Path<S, T> p) {
  return p.get(s);
}
template <class S, class T>
const T& ref(const S& s, Path<S, T> p) {
  return p.get(const_cast<S&>(s));
}
// A number (an integer reads as a float), in range; else a ConfigError at n.
double read_number(const toml::node& n, const dem::Range& r, const Unit& u, const std::string& file,
                   const std::string& key, const std::string& range);
std::int64_t read_integer(const toml::node& n, const dem::Range& r, std::int64_t lo,
                          std::int64_t hi, std::string_view bits, const std::string& file,
                          const std::string& key, const std::string& range);
std::string read_string(const toml::node& n, std::span<const std::string_view> names,
                        const std::string& file, const std::string& key);
bool read_bool(const toml::node& n, const std::string& file, const std::string& key);
}  // namespace detail

// Reads one key into s: its type, then its range in file units (every element of an array).
template <class S>
void read_field(const Field<S>& f, const toml::node& n, S& s, const std::string& file,
                Fields<S> fields) {
  const std::string key = dotted(f);
  const dem::Range r = key_range(f);
  const auto text = [&] { return range_text(r, fields); };
  std::visit(
      [&](const auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, double S::*> || std::is_same_v<T, Path<S, double>>) {
          detail::ref(s, m) = to_si(detail::read_number(n, r, f.unit, file, key, text()), f.unit);
        } else if constexpr (std::is_same_v<T, bool S::*> || std::is_same_v<T, Path<S, bool>>) {
          detail::ref(s, m) = detail::read_bool(n, file, key);
        } else if constexpr (std::is_same_v<T, std::int32_t S::*>) {
          s.*m = static_cast<std::int32_t>(detail::read_integer(
              n, r, std::numeric_limits<std::int32_t>::min(),
              std::numeric_limits<std::int32_t>::max(), "32-bit", file, key, text()));
        } else if constexpr (std::is_same_v<T, std::int64_t S::*>) {
          s.*m = detail::read_integer(n, r, std::numeric_limits<std::int64_t>::min(),
                                      std::numeric_limits<std::int64_t>::max(), "64-bit", file, key,
                                      text());
        } else if constexpr (std::is_same_v<T, std::uint64_t S::*>) {
          s.*m = static_cast<std::uint64_t>(
              detail::read_integer(n, r, 0, std::numeric_limits<std::int64_t>::max(),
                                   "non-negative", file, key, text()));
        } else if constexpr (std::is_same_v<T, Choice<S>>) {
          const std::string v = detail::read_string(n, m.names, file, key);
          m.set(s,
                static_cast<int>(std::find(m.names.begin(), m.names.end(), v) - m.names.begin()));
        } else if constexpr (std::is_same_v<T, std::string S::*>) {
          s.*m = detail::read_string(n, f.names, file, key);
        } else {
          using E = typename MemberOf<T>::Type;  // a vector (both Path cases are above)
          const toml::array* a = n.as_array();
          const std::string what =
              std::is_same_v<E, double> ? "an array of numbers" : "an array of strings";
          if (!a)
            throw error_at(
                &n, file, key,
                "expected " + what + ", got " + toml_type_name(n) + " (" + value_text(n) + ")");
          E& out = s.*m;
          out.clear();
          for (const toml::node& e : *a) {
            if constexpr (std::is_same_v<E, std::vector<double>>)
              out.push_back(to_si(detail::read_number(e, r, f.unit, file, key, text()), f.unit));
            else
              out.push_back(detail::read_string(e, f.names, file, key));
          }
        }
      },
      f.member);
}

// Reads every key of `fields` present in t (an absent key keeps s's value).
template <class S>
void read_fields(Fields<S> fields, const toml::table& t, S& s, const std::string& file) {
  for (const auto& f : fields)
    if (const toml::node* n = find(t, f.section, f.key)) read_field(f, *n, s, file, fields);
}

// Checks every value of s against its key's range (values set in code or from the command line
// as well as read ones); a ConfigError names the key, the file value and the allowed range, at
// the key's node in t when given.
template <class S>
void check_fields(Fields<S> fields, const S& s, const std::string& file,
                  const toml::table* t = nullptr) {
  for (const auto& f : fields) {
    const dem::Range r = key_range(f);
    const auto bad = [&](const std::string& value) {
      throw range_error(t ? find(*t, f.section, f.key) : nullptr, file, dotted(f), value,
                        range_text(r, fields));
    };
    std::visit(
        [&](const auto& m) {
          using T = std::decay_t<decltype(m)>;
          if constexpr (std::is_same_v<T, double S::*> || std::is_same_v<T, Path<S, double>>) {
            const double y = to_file(detail::ref(s, m), f.unit);
            if (!r.contains(y)) bad(number_text(y));
          } else if constexpr (std::is_same_v<T, std::vector<double> S::*>) {
            for (double x : s.*m)
              if (!r.contains(to_file(x, f.unit))) bad(number_text(to_file(x, f.unit)));
          } else if constexpr (std::is_same_v<T, std::int32_t S::*> ||
                               std::is_same_v<T, std::int64_t S::*> ||
                               std::is_same_v<T, std::uint64_t S::*>) {
            if (!r.contains(static_cast<double>(s.*m))) bad(std::to_string(s.*m));
          } else if constexpr (std::is_same_v<T, std::string S::*>) {
            if (!f.names.empty() &&
                std::find(f.names.begin(), f.names.end(), s.*m) == f.names.end())
              throw error_at(t ? find(*t, f.section, f.key) : nullptr, file, dotted(f),
                             dotted(f) + " = " + toml_quote(s.*m) +
                                 " is not allowed (allowed: " + names_text(f.names) + ")");
          }
        },
        f.member);
  }
}

// ---------------------------------------------------------------------------------------------
// Writing.

template <class S>
std::string write_value(const Field<S>& f, const S& s) {
  return std::visit(
      [&](const auto& m) -> std::string {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, double S::*> || std::is_same_v<T, Path<S, double>>) {
          return toml_float(to_file(detail::ref(s, m), f.unit));
        } else if constexpr (std::is_same_v<T, bool S::*> || std::is_same_v<T, Path<S, bool>>) {
          return detail::ref(s, m) ? "true" : "false";
        } else if constexpr (std::is_same_v<T, std::uint64_t S::*>) {
          if (s.*m > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
            throw std::out_of_range(dotted(f) + " = " + std::to_string(s.*m) +
                                    " does not fit a TOML integer (at most 2^63 - 1)");
          return std::to_string(s.*m);
        } else if constexpr (std::is_same_v<T, Choice<S>>) {
          const int i = m.get(s);
          if (i < 0 || i >= static_cast<int>(m.names.size()))
            throw std::out_of_range(dotted(f) + ": invalid enumerator " + std::to_string(i));
          return toml_quote(m.names[static_cast<size_t>(i)]);
        } else if constexpr (std::is_same_v<T, std::string S::*>) {
          return toml_quote(s.*m);
        } else if constexpr (std::is_same_v<T, std::vector<double> S::*>) {
          std::vector<std::string> v;
          for (double x : s.*m) v.push_back(toml_float(to_file(x, f.unit)));
          return "[" + join(v, ", ") + "]";
        } else if constexpr (std::is_same_v<T, std::vector<std::string> S::*>) {
          std::vector<std::string> v;
          for (const std::string& x : s.*m) v.push_back(toml_quote(x));
          return "[" + join(v, ", ") + "]";
        } else {
          return std::to_string(s.*m);
        }
      },
      f.member);
}

// The comment above a key: its doc, capitalised, and what it allows.
template <class S>
std::string key_comment(const Field<S>& f, Fields<S> fields) {
  std::string doc(f.doc);
  // A sentence starts with a capital, unless it starts with a name ("sigma_c / sigma_f ...").
  if (const std::string_view first = std::string_view(doc).substr(0, doc.find(' '));
      first.find('_') == std::string_view::npos)
    doc[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(doc[0])));
  const std::string allowed = allowed_text(f, fields);
  return comment(doc + (allowed.empty() ? "." : ". Allowed: " + allowed + "."));
}

// Every key of `section`, with its comment, as "key = value" lines.
template <class S>
void write_section(std::string& out, std::string_view section, Fields<S> fields, const S& s) {
  for (const auto& f : fields) {
    if (f.section != section) continue;
    out += key_comment(f, fields);
    out += std::string(f.key) + " = " + write_value(f, s) + "\n";
  }
}

template <class S>
bool equal(Fields<S> fields, const S& a, const S& b) {
  for (const auto& f : fields) {
    const bool same = std::visit(
        [&](const auto& m) {
          if constexpr (std::is_same_v<std::decay_t<decltype(m)>, Choice<S>>)
            return m.get(a) == m.get(b);
          else
            return detail::ref(a, m) == detail::ref(b, m);
        },
        f.member);
    if (!same) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// The key reference (docs/reference.md).

// Markdown: the header "| key | unit | allowed | default | meaning |", then one row per field
// of `section` ("" = every field), the defaults taken from `defaults`.
std::string reference_header();
std::string markdown_cell(std::string_view text);
template <class S>
std::string reference_rows(Fields<S> fields, const S& defaults, std::string_view section = {}) {
  std::string out;
  for (const auto& f : fields) {
    if (!section.empty() && f.section != section) continue;
    out +=
        "| `" + dotted(f) + "` | " + (f.unit.name.empty() ? "-" : std::string(f.unit.name)) +
        " | " + markdown_cell(allowed_text(f, fields).empty() ? "text" : allowed_text(f, fields)) +
        " | `" + markdown_cell(write_value(f, defaults)) + "` | " + markdown_cell(f.doc) + " |\n";
  }
  return out;
}

}  // namespace io
