// The strict reader of the dataset files (datasets/bohai/bohai.toml, datasets/confined/
// confined.toml): every error names the file, the key (dotted, with its line) and what was
// expected; a key nobody reads is an error (pbrt-style).
#pragma once

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "datasets/errors.h"
#include "datasets/range.h"
#include "io/schema.h"

namespace datasets {

// The shipped file at `relative` below the source tree's datasets/ (ICEDEM_DATASETS_DIR).
std::string dataset_path(std::string_view relative);

// Reads and parses a dataset file; a missing file, a non-ASCII character outside a string or a
// syntax error is a DatasetError naming the file (and line), `what` saying what was expected.
toml::table parse_dataset(const std::string& path, const std::string& what);

namespace detail {

// Test counts and specimen sides (the strengths' ranges are io/schema.h's, of measured ice).
constexpr dem::Range kSampleCount = dem::closed(1, 1e9);
constexpr dem::Range kSpecimenMm = dem::gt(0).in("mm");

inline std::string join(std::string_view parent, std::string_view key) {
  return parent.empty() ? std::string(key) : std::string(parent) + "." + std::string(key);
}

// Reads one file and names it, the key (dotted path) and the expectation in every error.
class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& problem,
                         const std::string& expected, const toml::node* node = nullptr) const {
    std::string where = path_ + ": key '" + key + "'";
    if (node && node->source().begin.line > 0) {
      where += " (line " + std::to_string(node->source().begin.line) + ")";
    }
    throw DatasetError(where + " " + problem + ": expected " + expected);
  }

  const toml::node& require(const toml::table& t, std::string_view parent, std::string_view key,
                            const std::string& expected) const {
    const toml::node* node = t.get(key);
    if (!node) fail(join(parent, key), "is missing", expected);
    return *node;
  }

  const toml::table& table(const toml::table& t, std::string_view parent,
                           std::string_view key) const {
    const std::string expected = "a table [" + join(parent, key) + "]";
    const toml::node& node = require(t, parent, key, expected);
    if (!node.is_table())
      fail(join(parent, key), "is " + io::toml_type_name(node), expected, &node);
    return *node.as_table();
  }

  std::string string(const toml::table& t, std::string_view parent, std::string_view key) const {
    const toml::node& node = require(t, parent, key, "a non-empty string");
    const auto value = node.value<std::string>();
    if (!node.is_string() || !value || value->empty()) {
      fail(join(parent, key), "is " + io::toml_type_name(node), "a non-empty string", &node);
    }
    return *value;
  }

  std::vector<std::string> strings(const toml::table& t, std::string_view parent,
                                   std::string_view key) const {
    const std::string expected = "an array of strings";
    const toml::node& node = require(t, parent, key, expected);
    if (!node.is_array())
      fail(join(parent, key), "is " + io::toml_type_name(node), expected, &node);
    std::vector<std::string> out;
    for (const toml::node& item : *node.as_array()) {
      if (!item.is_string()) {
        fail(join(parent, key), "holds " + io::toml_type_name(item), expected, &item);
      }
      out.push_back(*item.value<std::string>());
    }
    return out;
  }

  // A number in `range` (io/schema.h's ranges of measured ice).
  double number(const toml::table& t, std::string_view parent, std::string_view key,
                const dem::Range& range, const std::string& what) const {
    const std::string expected = what + " in " + range.text();
    const toml::node& node = require(t, parent, key, expected);
    if (!node.is_number())
      fail(join(parent, key), "is " + io::toml_type_name(node), expected, &node);
    const double v = *node.value<double>();
    if (!range.contains(v)) fail(join(parent, key), "is " + format_value(v), expected, &node);
    return v;
  }

  int positive_integer(const toml::table& t, std::string_view parent, std::string_view key) const {
    const std::string expected = "a positive integer in " + kSampleCount.text();
    const toml::node& node = require(t, parent, key, expected);
    if (!node.is_integer())
      fail(join(parent, key), "is " + io::toml_type_name(node), expected, &node);
    const std::int64_t v = *node.value<std::int64_t>();
    if (!kSampleCount.contains(static_cast<double>(v))) {
      fail(join(parent, key), "is " + std::to_string(v), expected, &node);
    }
    return static_cast<int>(v);
  }

  std::array<double, 3> triple_mm(const toml::table& t, std::string_view parent,
                                  std::string_view key) const {
    const std::string expected =
        "an array of three positive numbers [mm] (each in " + kSpecimenMm.text() + ")";
    const toml::node& node = require(t, parent, key, expected);
    if (!node.is_array() || node.as_array()->size() != 3) {
      fail(join(parent, key), "is " + io::toml_type_name(node) + " of the wrong shape", expected,
           &node);
    }
    std::array<double, 3> out{};
    for (size_t i = 0; i < 3; ++i) {
      const toml::node& item = *node.as_array()->get(i);
      const auto v = item.value<double>();
      if (!item.is_number() || !v || !kSpecimenMm.contains(*v)) {
        fail(join(parent, key), "holds " + io::toml_type_name(item), expected, &item);
      }
      out[i] = *v;
    }
    return out;
  }

  // pbrt-style: a key nobody reads is a typo, and a typo must fail loudly.
  void no_unknown_keys(const toml::table& t, std::string_view parent,
                       std::initializer_list<std::string_view> allowed) const {
    const std::vector<std::string> names(allowed.begin(), allowed.end());
    for (const auto& [key, node] : t) {
      if (std::find(names.begin(), names.end(), key.str()) != names.end()) continue;
      const auto close = io::suggestions(std::string(key.str()), names);
      fail(join(parent, key.str()),
           "is unknown" + (close.empty() ? "" : " (did you mean " + io::join(close, " or ") + "?)"),
           "one of " + io::join(names, ", "), &node);
    }
  }

  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace detail
}  // namespace datasets
