#include "datasets/bohai.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string_view>
#include <utility>

#include "datasets/errors.h"
#include "datasets/range.h"
#include "datasets/toml_reader.h"
#include "io/schema.h"

namespace datasets {

namespace {

using detail::join;
using detail::Reader;

// The paper rounds every value to 0.01: sigma_c / sigma_f of the rounded strengths can differ
// from the quoted ratio by up to about 0.016 (2.37 (0.005 / 2.56 + 0.005 / 1.08)).
constexpr double kRatioTolerance = 0.02;
}  // namespace

std::string default_bohai_path() {
  return dataset_path("bohai/bohai.toml");
}

BohaiDataset load_bohai(const std::string& path) {
  const toml::table root = parse_dataset(path, "the Bohai dataset");
  const Reader r(path);
  r.no_unknown_keys(root, "", {"provenance", "specimens", "samples", "targets"});

  BohaiDataset d;
  d.path = path;
  const toml::table& prov = r.table(root, "", "provenance");
  r.no_unknown_keys(prov, "provenance",
                    {"paper", "doi", "figure", "read_from", "known", "not_known", "licence"});
  d.paper = r.string(prov, "provenance", "paper");
  d.doi = r.string(prov, "provenance", "doi");
  d.figure = r.string(prov, "provenance", "figure");
  d.read_from = r.string(prov, "provenance", "read_from");
  d.known = r.strings(prov, "provenance", "known");
  d.not_known = r.strings(prov, "provenance", "not_known");
  d.licence = r.string(prov, "provenance", "licence");

  const toml::table& spec = r.table(root, "", "specimens");
  r.no_unknown_keys(spec, "specimens", {"compression_mm", "bending_mm"});
  d.compression_specimen_mm = r.triple_mm(spec, "specimens", "compression_mm");
  d.bending_specimen_mm = r.triple_mm(spec, "specimens", "bending_mm");

  const toml::table& samples = r.table(root, "", "samples");
  r.no_unknown_keys(samples, "samples", {"compression", "bending"});
  d.samples_compression = r.positive_integer(samples, "samples", "compression");
  d.samples_bending = r.positive_integer(samples, "samples", "bending");

  const toml::table& targets = r.table(root, "", "targets");
  if (targets.empty()) r.fail("targets", "is empty", "at least one [targets.<name>] table");
  const TargetIce* mean = nullptr;
  const TargetIce* maximum = nullptr;
  for (const auto& [key, node] : targets) {
    const std::string name(key.str());
    const std::string where = "targets." + name;
    if (!node.is_table())
      r.fail(where, "is " + io::toml_type_name(node), "a table [" + where + "]", &node);
    const toml::table& t = *node.as_table();
    r.no_unknown_keys(t, where, {"statistic", "sigma_c_MPa", "sigma_f_MPa", "ratio"});

    const std::string statistic = r.string(t, where, "statistic");
    if (statistic != "mean" && statistic != "maximum") {
      r.fail(where + ".statistic", "is '" + statistic + "'", "\"mean\" or \"maximum\"",
             t.get("statistic"));
    }
    TargetIce target;
    target.name = name;
    target.sigma_c_MPa =
        r.number(t, where, "sigma_c_MPa", io::kIceStrengthMPa, "a positive number");
    target.sigma_f_MPa =
        r.number(t, where, "sigma_f_MPa", io::kIceStrengthMPa, "a positive number");
    target.ratio = r.number(t, where, "ratio", io::kStrengthRatio, "a positive number");
    const double computed = target.sigma_c_MPa / target.sigma_f_MPa;
    if (std::abs(computed - target.ratio) > kRatioTolerance) {
      r.fail(where + ".ratio", "is " + format_value(target.ratio),
             "sigma_c_MPa / sigma_f_MPa = " + format_value(computed) + " within " +
                 format_value(kRatioTolerance),
             t.get("ratio"));
    }
    target.samples_c = d.samples_compression;
    target.samples_f = d.samples_bending;
    target.source =
        d.paper + ", doi:" + d.doi + ", " + d.figure + ", " + statistic + " of the Bohai Sea tests";
    const TargetIce& stored = d.targets.emplace(name, std::move(target)).first->second;
    (statistic == "mean" ? mean : maximum) = &stored;
  }
  // A mean above the maximum means the two tables were swapped or mistyped.
  if (mean && maximum &&
      (mean->sigma_c_MPa > maximum->sigma_c_MPa || mean->sigma_f_MPa > maximum->sigma_f_MPa)) {
    r.fail("targets." + mean->name, "exceeds the maximum [targets." + maximum->name + "]",
           "mean strengths no larger than the maximum ones", targets.get(mean->name));
  }
  return d;
}

TargetIce load_target(const std::string& name) {
  return load_target(name, default_bohai_path());
}

TargetIce load_target(const std::string& name, const std::string& path) {
  const BohaiDataset d = load_bohai(path);
  const auto it = d.targets.find(name);
  if (it != d.targets.end()) return it->second;
  std::string known;
  for (const auto& [n, t] : d.targets) known += (known.empty() ? "" : ", ") + n;
  throw DatasetError(path + ": key 'targets." + name + "' is missing: unknown target '" + name +
                     "', expected one of " + known);
}

}  // namespace datasets
