#include "datasets/confined.h"

#include <cmath>
#include <cstdint>
#include <set>

#include "datasets/toml_reader.h"

namespace datasets {

namespace {

using detail::join;
using detail::Reader;

constexpr dem::Range kTemperatureC = dem::closed(-60, 0).in("C");
constexpr dem::Range kStrainRate = dem::closed(1e-9, 10).in("1/s");
constexpr dem::Range kRatio = dem::closed_open(0, 1);
constexpr dem::Range kPressureMPa = dem::closed(0, 1000).in("MPa");
constexpr dem::Range kStrengthRatio = dem::closed(1e-3, 1e3);
constexpr dem::Range kSpread = dem::closed(0, 1e3);

const std::vector<std::string> kKinds{"ratio", "pressure", "measured", "plane-strain"};

// An array of numbers, each in `range`.
std::vector<double> numbers(const Reader& r, const toml::table& t, const std::string& parent,
                            std::string_view key, const dem::Range& range) {
  const std::string expected = "an array of numbers in " + range.text();
  const toml::node& node = r.require(t, parent, key, expected);
  if (!node.is_array())
    r.fail(join(parent, key), "is " + io::toml_type_name(node), expected, &node);
  std::vector<double> out;
  for (const toml::node& item : *node.as_array()) {
    const auto v = item.value<double>();
    if (!item.is_number() || !v || !range.contains(*v))
      r.fail(join(parent, key), "holds " + io::toml_type_name(item), expected, &item);
    out.push_back(*v);
  }
  return out;
}

// The tables of an array of tables [[parent.key]]; absent: none.
std::vector<const toml::table*> tables(const Reader& r, const toml::table& t,
                                       const std::string& parent, std::string_view key) {
  std::vector<const toml::table*> out;
  const toml::node* node = t.get(key);
  if (!node) return out;
  const std::string expected = "an array of tables [[" + join(parent, key) + "]]";
  if (!node->is_array_of_tables())
    r.fail(join(parent, key), "is " + io::toml_type_name(*node), expected, node);
  for (const toml::node& item : *node->as_array()) out.push_back(item.as_table());
  return out;
}

ConfinementKind kind(const Reader& r, const toml::table& t, const std::string& parent) {
  const std::string name = r.string(t, parent, "confinement");
  for (size_t k = 0; k < kKinds.size(); ++k)
    if (name == kKinds[k]) return static_cast<ConfinementKind>(k);
  r.fail(join(parent, "confinement"), "is \"" + name + "\"", "one of " + io::join(kKinds, ", "),
         t.get("confinement"));
}

ConfinedStrength strength(const Reader& r, const toml::table& t, const std::string& at,
                          ConfinementKind k) {
  r.no_unknown_keys(t, at,
                    {"confinement", "strain_rate_1_s", "temperature_C", "strength_ratio", "spread",
                     "samples", "source"});
  ConfinedStrength s;
  s.confinement =
      r.number(t, at, "confinement", k == ConfinementKind::Pressure ? kPressureMPa : kRatio,
               "the confinement");
  s.strain_rate_1_s = r.number(t, at, "strain_rate_1_s", kStrainRate, "a strain rate");
  s.temperature_C = r.number(t, at, "temperature_C", kTemperatureC, "a temperature");
  s.strength_ratio = r.number(t, at, "strength_ratio", kStrengthRatio, "a strength ratio");
  s.spread = r.number(t, at, "spread", kSpread, "a standard deviation");
  s.samples = r.positive_integer(t, at, "samples");
  s.source = r.string(t, at, "source");
  return s;
}

ConfinedStudy study(const Reader& r, const toml::table& t, const std::string& at) {
  r.no_unknown_keys(t, at,
                    {"id", "reference", "read", "ice", "loading", "test", "confinement",
                     "confinement_values", "temperatures_C", "strain_rates_1_s", "samples",
                     "findings", "not_known", "strength", "transition"});
  ConfinedStudy s;
  s.id = r.string(t, at, "id");
  s.reference = r.string(t, at, "reference");
  s.read = r.string(t, at, "read");
  s.ice = r.string(t, at, "ice");
  s.loading = r.string(t, at, "loading");
  s.test = r.string(t, at, "test");
  s.confinement = kind(r, t, at);
  s.confinement_values =
      numbers(r, t, at, "confinement_values",
              s.confinement == ConfinementKind::Pressure ? kPressureMPa : kRatio);
  s.temperatures_C = numbers(r, t, at, "temperatures_C", kTemperatureC);
  s.strain_rates_1_s = numbers(r, t, at, "strain_rates_1_s", kStrainRate);
  if (t.get("samples")) s.samples = r.positive_integer(t, at, "samples");
  s.findings = r.strings(t, at, "findings");
  s.not_known = r.strings(t, at, "not_known");
  for (const toml::table* x : tables(r, t, at, "strength"))
    s.strengths.push_back(strength(r, *x, at + ".strength", s.confinement));
  for (const toml::table* x : tables(r, t, at, "transition")) {
    r.no_unknown_keys(*x, at + ".transition", {"temperature_C", "ratio"});
    s.transitions.push_back(
        {r.number(*x, at + ".transition", "temperature_C", kTemperatureC, "a temperature"),
         r.number(*x, at + ".transition", "ratio", kRatio, "a ratio sigma_2 / sigma_1")});
  }
  return s;
}

}  // namespace

std::string default_confined_path() {
  return dataset_path("confined/confined.toml");
}

ConfinedDataset load_confined(const std::string& path) {
  const toml::table root = parse_dataset(path, "the confined compression dataset");
  const Reader r(path);
  r.no_unknown_keys(root, "", {"provenance", "study"});
  ConfinedDataset d;
  d.path = path;
  const toml::table& prov = r.table(root, "", "provenance");
  r.no_unknown_keys(prov, "provenance", {"read_from", "licence"});
  d.read_from = r.string(prov, "provenance", "read_from");
  d.licence = r.string(prov, "provenance", "licence");
  std::set<std::string> ids;
  const std::vector<const toml::table*> studies = tables(r, root, "", "study");
  for (size_t k = 0; k < studies.size(); ++k) {
    const std::string at = "study[" + std::to_string(k) + "]";
    d.studies.push_back(study(r, *studies[k], at));
    if (!ids.insert(d.studies.back().id).second)
      r.fail(at + ".id", "repeats \"" + d.studies.back().id + "\"", "a unique id",
             studies[k]->get("id"));
  }
  if (d.studies.empty()) r.fail("study", "is missing", "at least one [[study]]");
  return d;
}

const ConfinedStudy& find_study(const ConfinedDataset& d, const std::string& id) {
  std::vector<std::string> known;
  for (const ConfinedStudy& s : d.studies) {
    if (s.id == id) return s;
    known.push_back(s.id);
  }
  throw DatasetError(d.path + ": no study \"" + id + "\": known are " + io::join(known, ", "));
}

const ConfinedStrength& strength_at(const ConfinedStudy& s, double confinement) {
  for (const ConfinedStrength& x : s.strengths)
    if (x.confinement == confinement) return x;
  throw DatasetError("study \"" + s.id + "\" (" + s.read + " read) holds no confined strength at " +
                     format_value(confinement) +
                     ": give the confined strength explicitly (datasets/README.md)");
}

}  // namespace datasets
