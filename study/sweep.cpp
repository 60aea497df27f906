#include "study/sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <span>
#include <sstream>

#include "io/schema.h"
#include "io/toml_text.h"

namespace study {
namespace {

using io::ConfigError;

// More runs than this is a typo in a range, not a study (every append rewrites the table).
constexpr std::size_t kMaxRuns = 100000;

struct Where {
  int line = 0, column = 0;
};
Where where(const toml::node& n) {
  return {static_cast<int>(n.source().begin.line), static_cast<int>(n.source().begin.column)};
}
Where where(const toml::key& k) {
  return {static_cast<int>(k.source().begin.line), static_cast<int>(k.source().begin.column)};
}
ConfigError error(const std::string& file, const std::string& key, const std::string& detail,
                  Where w = {}) {
  return ConfigError(file, key, detail, w.line, w.column);
}

using io::join;

// The sections of a run file ("material", "run", ...), from the config's own key list.
const std::set<std::string>& sections() {
  static const std::set<std::string> s = [] {
    std::set<std::string> out;
    for (const std::string& k : io::known_keys())
      if (const auto dot = k.find('.'); dot != std::string::npos) out.insert(k.substr(0, dot));
    return out;
  }();
  return s;
}

using io::unknown_key_detail;  // the run configuration's "unknown key (did you mean ...?)"

// Values are rounded to 12 significant digits, so a range step lands on the decimal the user
// means (0.1 + 2 x 0.1 is 0.3, not 0.30000000000000004) and the table prints cleanly.
double round12(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return std::strtod(buf, nullptr);
}

bool numeric(const AxisValue& v) {
  return std::holds_alternative<std::int64_t>(v) || std::holds_alternative<double>(v);
}
double as_double(const AxisValue& v) {
  if (const auto* i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
  return std::get<double>(v);
}
bool same_value(const AxisValue& a, const AxisValue& b) {
  if (numeric(a) && numeric(b)) return as_double(a) == as_double(b);
  return a == b;
}

std::unique_ptr<toml::node> to_node(const AxisValue& v) {
  return std::visit(
      [](const auto& x) -> std::unique_ptr<toml::node> {
        using T = std::decay_t<decltype(x)>;
        return std::make_unique<toml::value<T>>(x);
      },
      v);
}

// A configuration key written in a key map ([set], [axes]): either "section.key" in quotes or
// nested as [axes.section] key = ...
struct KeyEntry {
  std::string key;
  const toml::node* node;
  Where at;
};

std::vector<KeyEntry> key_entries(const toml::table& t, const std::string& file,
                                  const std::string& label, bool axes) {
  std::vector<KeyEntry> out;
  std::set<std::string> seen;
  const auto add = [&](std::string key, const toml::node& n, Where w) {
    if (key == "scene")
      throw error(file, label + ".scene", "the scenes are given by sweep.scenes, not by " + label,
                  w);
    if (!io::is_known_key(key)) throw error(file, label + "." + key, unknown_key_detail(key), w);
    if (!seen.insert(key).second)
      throw error(file, label + "." + key, "is given twice (dotted and nested?)", w);
    out.push_back({std::move(key), &n, w});
  };
  for (const auto& [k, n] : t) {
    const std::string name(k.str());
    const toml::table* sub = n.as_table();
    // A section written nested; an axis range table is not a section (its keys are from, to...).
    if (sub && sections().count(name) && !(axes && sub->contains("from"))) {
      for (const auto& [k2, n2] : *sub) add(name + "." + std::string(k2.str()), n2, where(k2));
    } else {
      add(name, n, where(k));
    }
  }
  // File order: toml++ keeps tables sorted by name, the source positions keep the order written.
  std::stable_sort(out.begin(), out.end(), [](const KeyEntry& a, const KeyEntry& b) {
    return std::pair(a.at.line, a.at.column) < std::pair(b.at.line, b.at.column);
  });
  return out;
}

// The sweep file's tables and the keys that take a file or a table (what the reference lists
// beside the schema rows below; reject_unknown_keys knows them as keys or sections).
struct SweepTable {
  std::string_view table, key, allowed, doc;
};
constexpr SweepTable kSweepTables[] = {
    {"", "sweep", "table", "the sweep's name, description and scenes"},
    {"", "base", "table", "the base run configuration of each scene"},
    {"", "set", "table of run keys",
     "overrides applied to every scene, e.g. \"run.dt_fraction\" = 0.8"},
    {"", "axes", "table of run keys", "the axes, in file order (the first varies slowest)"},
    {"base", "compression", "a run file or a table",
     "a run file relative to the sweep file, or a table: an "
     "optional `file` plus run-file sections overriding it"},
    {"base", "bending", "a run file or a table", "as base.compression, for the bending scene"},
};

// The [sweep] table.
struct SweepHead {
  std::string name, description;
  std::vector<std::string> scenes;
  std::int64_t realizations = 1;
};
constexpr std::string_view kSceneNames[] = {"compression", "bending"};
const io::Field<SweepHead> kHeadFields[] = {
    {"sweep", "name", &SweepHead::name, io::kOne, io::kAny,
     "name of the sweep (default: the file's stem)"},
    {"sweep", "description", &SweepHead::description, io::kOne, io::kAny, "for people"},
    {"sweep", "scenes", &SweepHead::scenes, io::kOne, io::kAny,
     "the scenes every point runs, each once", "", kSceneNames},
    {"sweep", "realizations", &SweepHead::realizations, io::kOne, dem::closed(1, 1000),
     "samples per point: a last axis imperfections.seed = seed, seed + 1, ... of the first "
     "scene's base (random packings or imperfections; each run a row of its own)"},
};

// An axis written as a range table; its section is the axis ("axes.material.mu_b").
struct AxisRange {
  double from = 0, to = 0;
  std::int64_t steps = 0;
  double step = 0;
  std::string scale = "linear";
};
constexpr std::string_view kScaleNames[] = {"linear", "log"};
constexpr dem::Range kFinite =
    dem::open(-dem::Range::kInf, dem::Range::kInf).because("any finite number");
const io::Field<AxisRange> kRangeFields[] = {
    {"axes.<key>", "from", &AxisRange::from, io::kOne, kFinite, "first value of a range"},
    {"axes.<key>", "to", &AxisRange::to, io::kOne, kFinite, "last value of a range (included)"},
    {"axes.<key>", "steps", &AxisRange::steps, io::kOne,
     dem::closed(1, static_cast<double>(kMaxRuns)), "number of values, ends included (or `step`)"},
    {"axes.<key>", "step", &AxisRange::step, io::kOne, dem::gt(0),
     "linear spacing; to - from a whole number of steps (or `steps`)"},
    {"axes.<key>", "scale", &AxisRange::scale, io::kOne, io::kAny,
     "spacing of a `steps` range (log: from, to > 0)", "", kScaleNames},
};

template <class S>
std::vector<std::string> dotted_keys(std::span<const io::Field<S>> fields) {
  std::vector<std::string> out;
  for (const auto& f : fields) out.push_back(io::dotted(f));
  return out;
}

// Unknown keys of the sweep file's own tables ([set] and [axes] hold run keys, checked by the
// run configuration's schema in key_entries).
void reject_unknown_sweep_keys(const toml::table& t, const std::string& file) {
  std::vector<std::string> known = dotted_keys<SweepHead>(kHeadFields);
  for (const SweepTable& k : kSweepTables)
    known.push_back(k.table.empty() ? std::string(k.key)
                                    : std::string(k.table) + "." + std::string(k.key));
  io::reject_unknown_keys(t, file, known, {"sweep", "base"});
}

std::string resolve_path(const std::string& sweep_file, const std::string& rel) {
  namespace fs = std::filesystem;
  const fs::path p(rel);
  if (p.is_absolute()) return rel;
  return (fs::path(sweep_file).parent_path() / p).lexically_normal().string();
}

// A base run file, checked on its own first so that its errors carry its own lines.
toml::table read_run_file(const std::string& path) {
  toml::table t = io::read_toml_file(path);
  io::parse_config(t, path);
  return t;
}

// The base table of one scene: its run file and inline sections, then [set], then the scene.
toml::table base_table(const toml::table& root, const std::string& file, const std::string& scene,
                       const std::vector<KeyEntry>& common) {
  toml::table t;
  const toml::node* b = nullptr;
  if (const toml::table* base = root.get_as<toml::table>("base")) b = base->get(scene);
  const std::string label = "base." + scene;
  if (b) {
    if (const auto* s = b->as_string()) {
      t = read_run_file(resolve_path(file, s->get()));
    } else if (const auto* inl = b->as_table()) {
      if (const toml::node* f = inl->get("file")) {
        const auto* fs = f->as_string();
        if (!fs)
          throw error(file, label + ".file",
                      "expected a string (a run file), got " + io::toml_type_name(*f), where(*f));
        t = read_run_file(resolve_path(file, fs->get()));
      }
      for (const auto& [k, n] : *inl) {
        const std::string name(k.str());
        if (name == "file") continue;
        const toml::table* sec = n.as_table();
        if (!sections().count(name) || !sec)
          throw error(file, label + "." + name,
                      "expected `file` or a run-file section table (" +
                          join({sections().begin(), sections().end()}, ", ") + ")",
                      where(k));
        for (const auto& [k2, n2] : *sec) {
          const std::string key = name + "." + std::string(k2.str());
          if (!io::is_known_key(key))
            throw error(file, label + "." + key, unknown_key_detail(key), where(k2));
          io::set_value(t, key, n2);
        }
      }
    } else {
      throw error(file, label, "expected a run file name or a table, got " + io::toml_type_name(*b),
                  where(*b));
    }
  }
  for (const KeyEntry& e : common) io::set_value(t, e.key, *e.node);
  io::set_value(t, "scene", toml::value<std::string>(scene));
  return t;
}

// Run-file text without comments and blank lines: what the fingerprint hashes.
std::string canonical(const std::string& toml_text) {
  std::istringstream in(toml_text);
  std::string out, line;
  while (std::getline(in, line)) {
    bool quoted = false;
    std::size_t cut = line.size();
    for (std::size_t i = 0; i < line.size(); ++i) {
      if (line[i] == '"' && (i == 0 || line[i - 1] != '\\')) quoted = !quoted;
      if (line[i] == '#' && !quoted) {
        cut = i;
        break;
      }
    }
    line.resize(cut);
    while (!line.empty() && (line.back() == ' ' || line.back() == '\t')) line.pop_back();
    if (!line.empty()) out += line + "\n";
  }
  return out;
}

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string describe_point(const Sweep& s, const RunPoint& r) {
  std::string d = "run " + std::to_string(r.index) + ": scene " + s.scenes[r.scene];
  for (std::size_t a = 0; a < s.axes.size(); ++a)
    d += ", " + s.axes[a].key + " = " + to_text(s.axes[a].values[r.choice[a]]);
  return d;
}

}  // namespace

std::string to_text(const AxisValue& v) {
  return std::visit(
      [](const auto& x) -> std::string {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, std::int64_t>) {
          return std::to_string(x);
        } else if constexpr (std::is_same_v<T, double>) {
          char buf[32];
          std::snprintf(buf, sizeof buf, "%.15g", x);
          return buf;
        } else if constexpr (std::is_same_v<T, bool>) {
          return x ? "true" : "false";
        } else {
          return io::toml_quote(x);
        }
      },
      v);
}

std::string sweep_reference() {
  std::string out;
  const auto table = [&](std::string_view name) {
    out += "\n### " + (name.empty() ? std::string("top level") : "[" + std::string(name) + "]") +
           "\n\n| key | allowed | meaning |\n|---|---|---|\n";
  };
  const auto row = [&](const std::string& key, std::string_view allowed, std::string_view doc) {
    out +=
        "| `" + key + "` | " + io::markdown_cell(allowed) + " | " + io::markdown_cell(doc) + " |\n";
  };
  const auto tables = [&](std::string_view name) {
    table(name);
    for (const SweepTable& k : kSweepTables)
      if (k.table == name)
        row(name.empty() ? std::string(k.key) : std::string(name) + "." + std::string(k.key),
            k.allowed, k.doc);
  };
  const auto fields = [&]<class S>(std::span<const io::Field<S>> rows) {
    table(rows.front().section);
    for (const auto& f : rows) {
      const std::string allowed = io::allowed_text(f, rows);
      row(io::dotted(f), allowed.empty() ? "text" : allowed, f.doc);
    }
  };
  tables("");
  fields(std::span<const io::Field<SweepHead>>(kHeadFields));
  tables("base");
  fields(std::span<const io::Field<AxisRange>>(kRangeFields));
  return out;
}

std::string key_unit(const std::string& dotted_key) {
  static const std::pair<const char*, const char*> kSuffixes[] = {
      {"_MPa", "MPa"}, {"_GPa", "GPa"}, {"_mm", "mm"}, {"_m_s", "m/s"}, {"_kg_m3", "kg/m^3"}};
  for (const auto& [suffix, unit] : kSuffixes) {
    const std::string s = suffix;
    if (dotted_key.size() > s.size() &&
        dotted_key.compare(dotted_key.size() - s.size(), s.size(), s) == 0)
      return unit;
  }
  return "";
}

namespace {

// An axis written as a list: its values as written.
std::vector<AxisValue> list_values(const toml::array& a, const toml::node& n,
                                   const std::string& file, const std::string& key) {
  if (a.empty()) throw error(file, key, "the axis is empty (give at least one value)", where(n));
  std::vector<AxisValue> values;
  for (const toml::node& e : a) {
    if (const auto* i = e.as_integer())
      values.emplace_back(i->get());
    else if (const auto* d = e.as_floating_point())
      values.emplace_back(d->get());
    else if (const auto* b = e.as_boolean())
      values.emplace_back(b->get());
    else if (const auto* s = e.as_string())
      values.emplace_back(s->get());
    else
      throw error(file, key,
                  "axis values must be numbers, booleans or strings, got " + io::toml_type_name(e),
                  where(e));
  }
  return values;
}

// A range table read through its schema rows, each key named under the axis.
AxisRange read_range(const toml::table& r, const toml::node& n, const std::string& file,
                     const std::string& key) {
  std::vector<io::Field<AxisRange>> fields(std::begin(kRangeFields), std::end(kRangeFields));
  for (auto& f : fields) f.section = key;
  io::reject_unknown_keys(r, file, dotted_keys<AxisRange>(fields), {key}, key);
  AxisRange a;
  for (const auto& f : fields)
    if (const toml::node* v = r.get(f.key)) io::read_field<AxisRange>(f, *v, a, file, fields);
  for (const char* name : {"from", "to"})
    if (!r.get(name))
      throw error(file, key + "." + name, "a range needs `" + std::string(name) + "`", where(n));
  if ((r.get("steps") != nullptr) == (r.get("step") != nullptr))
    throw error(file, key,
                "a range needs exactly one of `steps` (number of values, ends included) or "
                "`step` (linear spacing)",
                where(n));
  return a;
}

// The number of values of a range: `steps`, or the whole number of `step`s from `from` to `to`.
std::int64_t range_count(const AxisRange& a, const toml::table& r, const toml::node& n,
                         const std::string& file, const std::string& key) {
  std::int64_t count = a.steps;
  if (const toml::node* steps = r.get("steps")) {
    if (count == 1 && a.from != a.to)
      throw error(file, key + ".steps", "steps = 1 needs from = to", where(*steps));
  } else {
    const toml::node& step = *r.get("step");
    if (a.scale == "log")
      throw error(file, key + ".step", "a log range takes `steps`, not `step`", where(step));
    const double k = std::fabs(a.to - a.from) / a.step;
    if (std::fabs(k - std::round(k)) > 1e-9 * std::max(1.0, k))
      throw error(file, key + ".step",
                  "to - from is not a whole number of steps (use `steps` for a count)",
                  where(step));
    count = static_cast<std::int64_t>(std::llround(k)) + 1;
  }
  if (static_cast<std::size_t>(count) > kMaxRuns)
    throw error(
        file, key,
        std::to_string(count) + " values on one axis (limit " + std::to_string(kMaxRuns) + ")",
        where(n));
  if (a.scale == "log" && !(a.from > 0 && a.to > 0))
    throw error(file, key, "a log range needs from > 0 and to > 0", where(n));
  return count;
}

// An axis written as a range table. Whole-number ends and spacing give integers (seeds, step
// counts); anything else floats.
std::vector<AxisValue> range_values(const toml::table& r, const toml::node& n,
                                    const std::string& file, const std::string& key) {
  const AxisRange a = read_range(r, n, file, key);
  const std::int64_t count = range_count(a, r, n, file, key);
  const auto is_int = [&](const char* name) {
    const toml::node* v = r.get(name);
    return v == nullptr || v->is_integer();
  };
  bool integral = a.scale == "linear" && r.get("from")->is_integer() && r.get("to")->is_integer() &&
                  is_int("step");
  std::vector<double> v(count);
  for (std::int64_t i = 0; i < count; ++i) {
    const double f = count == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(count - 1);
    double x =
        a.scale == "log" ? a.from * std::pow(a.to / a.from, f) : a.from + f * (a.to - a.from);
    if (i == 0) x = a.from;
    if (i == count - 1) x = a.to;
    v[i] = round12(x);
    if (v[i] != std::round(v[i])) integral = false;
  }
  std::vector<AxisValue> values;
  for (double x : v) {
    if (integral)
      values.emplace_back(static_cast<std::int64_t>(std::llround(x)));
    else
      values.emplace_back(x);
  }
  return values;
}

}  // namespace

std::vector<AxisValue> expand_axis(const toml::node& n, const std::string& file,
                                   const std::string& key) {
  std::vector<AxisValue> values;
  if (const toml::array* a = n.as_array())
    values = list_values(*a, n, file, key);
  else if (const toml::table* r = n.as_table())
    values = range_values(*r, n, file, key);
  else
    throw error(file, key,
                "expected a list of values or a range {from, to, steps | step, scale}, got " +
                    io::toml_type_name(n),
                where(n));
  for (std::size_t i = 0; i < values.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (same_value(values[i], values[j]))
        throw error(file, key, "the value " + to_text(values[i]) + " appears twice", where(n));
  return values;
}

namespace {

// The [sweep] table: the name (the file's stem unless given) and the scenes, each once.
void read_head(const toml::table& t, const std::string& file, Sweep& s) {
  if (!t.get_as<toml::table>("sweep"))
    throw error(file, "sweep", "a sweep file needs a [sweep] table with `scenes`");
  SweepHead head;
  head.name = std::filesystem::path(file).stem().string();
  io::read_fields<SweepHead>(kHeadFields, t, head, file);
  const toml::node* sc = io::find(t, "sweep", "scenes");
  if (head.scenes.empty())
    throw error(file, "sweep.scenes",
                "expected a non-empty list of scenes, e.g. [\"compression\", \"bending\"]",
                sc ? where(*sc) : Where{});
  for (std::size_t i = 0; i < head.scenes.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (head.scenes[i] == head.scenes[j])
        throw error(file, "sweep.scenes", "\"" + head.scenes[i] + "\" is listed twice",
                    where(*sc->as_array()->get(i)));
  s.name = head.name;
  s.scenes = head.scenes;
  s.realizations = static_cast<int>(head.realizations);
}

// The run keys of [set] or [axes] (`name`), in file order; none when the table is absent.
std::vector<KeyEntry> key_table(const toml::table& t, const std::string& file,
                                const std::string& name, const std::string& what, bool axes) {
  const toml::node* n = t.get(name);
  if (!n) return {};
  if (!n->is_table()) throw error(file, name, "expected " + what, where(*n));
  return key_entries(*n->as_table(), file, name, axes);
}

// More runs than kMaxRuns: bad input at `key` (an axis, or the realizations that multiply them).
void check_run_count(std::size_t points, const Sweep& s, const std::string& file,
                     const std::string& key, Where at) {
  if (points * s.scenes.size() > kMaxRuns)
    throw error(file, key, "the product of the axes exceeds " + std::to_string(kMaxRuns) + " runs",
                at);
}

// The axes, each expanded; the number of parameter points (their product).
std::size_t read_axes(const std::vector<KeyEntry>& entries, const std::string& file, Sweep& s) {
  std::size_t points = 1;
  for (const KeyEntry& e : entries) {
    s.axes.push_back({e.key, expand_axis(*e.node, file, "axes." + e.key)});
    points *= s.axes.back().values.size();
    check_run_count(points, s, file, "axes", e.at);
  }
  return points;
}

// sweep.realizations > 1: the seed axis, last so that a point's realizations run side by side.
// Seeds follow the first scene's base seed; the samples must differ by seed in every scene.
void add_realization_axis(const toml::table& t, const std::string& file,
                          std::vector<KeyEntry>& axis_entries, std::size_t& points, Sweep& s) {
  if (s.realizations <= 1) return;
  const toml::node* n = io::find(t, "sweep", "realizations");
  const Where at = n ? where(*n) : Where{};
  for (const Axis& a : s.axes)
    if (a.key == "imperfections.seed")
      throw error(file, "sweep.realizations",
                  "an axis imperfections.seed and realizations both set the seed; give one", at);
  for (std::size_t k = 0; k < s.base.size(); ++k)
    if (!io::seed_varies_sample(s.base[k]))
      throw error(file, "sweep.realizations",
                  std::to_string(s.realizations) +
                      " realizations need samples that differ by "
                      "seed, and scene " +
                      s.scenes[k] +
                      " is a perfect lattice (set lattice = "
                      "\"random\", imperfections.position_jitter or weibull_modulus)",
                  at);
  Axis seeds{"imperfections.seed", {}};
  const std::uint64_t first = s.base.front().material.seed;
  for (int r = 0; r < s.realizations; ++r)
    seeds.values.push_back(static_cast<std::int64_t>(first + static_cast<std::uint64_t>(r)));
  s.axes.push_back(std::move(seeds));
  axis_entries.push_back({"imperfections.seed", nullptr, at});
  points *= static_cast<std::size_t>(s.realizations);
  check_run_count(points, s, file, "sweep.realizations", at);
}

// Base configurations, each validated on its own first so that its errors name its file.
std::vector<toml::table> read_bases(const toml::table& t, const std::string& file,
                                    const std::vector<KeyEntry>& common, Sweep& s) {
  if (const toml::node* b = t.get("base"); b && !b->is_table())
    throw error(file, "base", "expected a table", where(*b));
  std::vector<toml::table> bases;
  for (const std::string& scene : s.scenes) {
    try {
      bases.push_back(base_table(t, file, scene, common));
      s.base.push_back(io::parse_config(bases.back(), file));
    } catch (const ConfigError& e) {
      if (e.line > 0 && e.file == file) throw;  // already points into the sweep file
      throw ConfigError(e.file.empty() ? file : e.file, e.key,
                        e.detail + " (base configuration of scene " + scene + " in " + file + ")",
                        e.line, e.column);
    }
  }
  return bases;
}

// Run r of the product: its base with the axis values of its point, validated. A value made by
// the sweep has no source line: an error points at its axis instead.
void configure_run(RunPoint& r, const toml::table& base,
                   const std::vector<std::vector<std::unique_ptr<toml::node>>>& nodes,
                   const std::vector<KeyEntry>& axis_entries, const std::string& file,
                   const Sweep& s) {
  toml::table cfg = base;
  for (std::size_t a = 0; a < s.axes.size(); ++a)
    io::set_value(cfg, s.axes[a].key, *nodes[a][r.choice[a]]);
  try {
    r.config = io::parse_config(cfg, file);
  } catch (const ConfigError& e) {
    Where at{e.line, e.column};
    if (e.line == 0 && (e.file == file || e.file.empty()))
      for (std::size_t a = 0; a < s.axes.size(); ++a)
        if (s.axes[a].key == e.key) at = axis_entries[a].at;
    throw ConfigError(e.file.empty() ? file : e.file, e.key,
                      e.detail + " (" + describe_point(s, r) + ")", at.line, at.column);
  }
}

// The product of the axes, every point of every scene validated, and its fingerprint.
void expand_runs(const std::vector<toml::table>& bases, const std::vector<KeyEntry>& axis_entries,
                 std::size_t points, const std::string& file, Sweep& s) {
  std::vector<std::vector<std::unique_ptr<toml::node>>> nodes(s.axes.size());
  for (std::size_t a = 0; a < s.axes.size(); ++a)
    for (const AxisValue& v : s.axes[a].values) nodes[a].push_back(to_node(v));
  std::string canon = "icedem sweep 1\n";
  s.runs.reserve(points * s.scenes.size());
  for (std::size_t p = 0; p < points; ++p) {
    std::vector<std::size_t> choice(s.axes.size());
    for (std::size_t a = s.axes.size(), rest = p; a-- > 0;) {
      choice[a] = rest % s.axes[a].values.size();
      rest /= s.axes[a].values.size();
    }
    for (std::size_t k = 0; k < s.scenes.size(); ++k) {
      RunPoint r;
      r.index = p * s.scenes.size() + k;
      r.point = p;
      r.scene = k;
      r.choice = choice;
      configure_run(r, bases[k], nodes, axis_entries, file, s);
      canon += "run " + std::to_string(r.index) + " " + s.scenes[k] + "\n" +
               canonical(io::to_toml(r.config));
      s.runs.push_back(std::move(r));
    }
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fnv1a(canon)));
  s.fingerprint = "sweep1-" + std::string(hex) + "-" + std::to_string(s.runs.size());
}

}  // namespace

Sweep parse_sweep(const toml::table& t, const std::string& file, const std::string& text) {
  Sweep s;
  s.file = file;
  s.text = text;
  reject_unknown_sweep_keys(t, file);
  read_head(t, file, s);
  const std::vector<KeyEntry> common = key_table(t, file, "set", "a table of keys", false);
  std::vector<KeyEntry> axis_entries = key_table(t, file, "axes", "a table of axes", true);
  std::size_t points = read_axes(axis_entries, file, s);
  const std::vector<toml::table> bases = read_bases(t, file, common, s);
  add_realization_axis(t, file, axis_entries, points, s);
  expand_runs(bases, axis_entries, points, file, s);
  return s;
}

Sweep load_sweep(const std::string& path, const std::string& section) {
  toml::table t = io::read_toml_file(path);
  if (!section.empty()) {
    if (!t.contains("set")) t.insert("set", toml::table{});
    if (toml::table* set = t.get_as<toml::table>("set"))  // else parse_sweep says what is wrong
      for (const char* scene : {"compression", "bending"}) {
        if (toml::table* nested = set->get_as<toml::table>(scene)) nested->erase("section");
        set->insert_or_assign(std::string(scene) + ".section", section);
      }
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  try {
    return parse_sweep(t, path, text.str());
  } catch (const dem::ParameterError& e) {
    throw io::ConfigError(path, "", e.what());  // a range the schema does not check
  }
}

}  // namespace study
