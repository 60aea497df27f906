#include "calibrate/dem/run_ensemble_fields.h"

#include <cmath>
#include <type_traits>

#include "calibrate/problem/report_text.h"
#include "io/schema.h"
#include "io/text_lines.h"

namespace cal {
namespace {

using E = EnsembleRuns;
using enum EnsembleObject;
using enum EnsembleWhen;

// clang-format off
// One row per key; the JSON's order is this order (the top-level keys, then "repeat").
const EnsembleField kFields[] = {
  {.key = "peak_stress_sd_MPa", .when = Realizations, .unit = "MPa",
   .get = [](const E& e) -> EnsembleValue { return e.sd; },
   .doc = "sample standard deviation of the runs' peak stresses (the summary: std)"},
  {.key = "peak_stress_sem_MPa", .when = Realizations, .unit = "MPa",
   .get = [](const E& e) -> EnsembleValue { return e.stats.sem; },
   .doc = "standard error of their mean, the reported peak_stress_MPa (the summary: sem)"},
  {.key = "realizations", .when = Realizations,
   .get = [](const E& e) -> EnsembleValue { return static_cast<long long>(e.options.realizations); },
   .doc = "samples, seeds seed, seed + 1, ... (the summary: seeds)"},
  {.key = "peak_stress_cv", .when = Realizations,
   .get = [](const E& e) -> EnsembleValue { return e.stats.cv; },
   .doc = "coefficient of variation of the peak stresses, sd / mean (the summary: seed-to-seed CV in %)"},
  {.key = "field_cv", .when = Realizations,
   .get = [](const E&) -> EnsembleValue { return std::vector<double>{kFieldScatterCvLow, kFieldScatterCvHigh}; },
   .doc = "the CV of field tests of sea ice, low and high (docs/calibration.md; the summary: in %)"},
  {.key = "n", .object = Repeat, .get = [](const E& e) -> EnsembleValue {
     return static_cast<long long>(e.values_MPa.size()); },
   .doc = "runs", .label = "seeds"},
  {.key = "mean_MPa", .object = Repeat, .unit = "MPa",
   .get = [](const E& e) -> EnsembleValue { return e.stats.mean; },
   .doc = "mean of their peak stresses", .label = "mean"},
  {.key = "std_MPa", .object = Repeat, .unit = "MPa",
   .get = [](const E& e) -> EnsembleValue { return e.sd; },
   .doc = "their sample standard deviation", .label = "std", .format = "%.3g"},
  {.key = "sem_MPa", .object = SummaryOnly, .unit = "MPa",
   .get = [](const E& e) -> EnsembleValue { return e.stats.sem; },
   .doc = "standard error of the mean", .label = "sem", .format = "%.3g"},
  {.key = "cv_percent", .object = SummaryOnly, .unit = "%",
   .get = [](const E& e) -> EnsembleValue { return 100 * e.stats.cv; },
   .doc = "peak_stress_cv in %", .label = "seed-to-seed CV", .format = "%.2g"},
  {.key = "values_MPa", .object = Repeat, .unit = "MPa",
   .get = [](const E& e) -> EnsembleValue { return e.values_MPa; },
   .doc = "each run's peak stress, in seed order"},
  {.key = "field_cv_percent", .object = SummaryOnly, .unit = "%",
   .get = [](const E&) -> EnsembleValue {
     return std::vector<double>{100 * kFieldScatterCvLow, 100 * kFieldScatterCvHigh}; },
   .doc = "field_cv in %", .label = "field tests of sea ice", .format = "%.0f"},
};
// clang-format on

void add(io::Json& j, std::string_view key, const EnsembleValue& v) {
  std::visit([&](const auto& x) { j.add(key, x); }, v);
}

// A value in the summary's words; "" for a number not measured.
std::string value_text(const EnsembleField& f, const EnsembleValue& v) {
  std::string s = std::visit(
      [&](const auto& x) -> std::string {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, long long>)
          return std::to_string(x);
        else if constexpr (std::is_same_v<T, double>)
          return std::isfinite(x) ? formatted(x, f.format) : "";
        else {
          std::string l;
          for (double e : x) l += (l.empty() ? "" : ", ") + formatted(e, f.format);
          return l;
        }
      },
      v);
  return s.empty() || f.unit.empty() ? s : s + " " + std::string(f.unit);
}

}  // namespace

EnsembleRuns ensemble_runs(const std::vector<dem::Result>& runs, const RunEnsembleOptions& o) {
  EnsembleRuns e{o, peak_values_MPa(runs), {}, 0};
  e.stats = ensemble_stats(e.values_MPa);
  e.sd = e.values_MPa.size() > 1 ? e.stats.sd : 0;
  return e;
}

std::span<const EnsembleField> ensemble_fields() {
  return kFields;
}

void add_ensemble_keys(io::Json& j, const std::vector<dem::Result>& runs,
                       const RunEnsembleOptions& o) {
  const EnsembleRuns e = ensemble_runs(runs, o);
  io::Json repeat;
  bool any_repeat = false;
  for (const EnsembleField& f : kFields) {
    if (f.object == SummaryOnly || !f.there(e)) continue;
    add(f.object == Top ? j : repeat, f.key, f.get(e));
    any_repeat = any_repeat || f.object == Repeat;
  }
  if (any_repeat) j.add("repeat", repeat);
}

std::string ensemble_text(const EnsembleRuns& e) {
  io::TextLines lines;
  for (const EnsembleField& f : kFields) {
    if (f.label.empty() || !f.there(e)) continue;
    const std::string v = value_text(f, f.get(e));
    if (!v.empty()) lines.add(f.label, v);
  }
  return lines.str();
}

std::string ensemble_fields_reference() {
  std::string out = "| key | unit | with | meaning |\n|---|---|---|---|\n";
  for (const EnsembleField& f : kFields) {
    if (f.object == SummaryOnly) continue;
    const std::string key = (f.object == Repeat ? "repeat." : "") + std::string(f.key);
    out += "| `" + key + "` | " + (f.unit.empty() ? "-" : std::string(f.unit)) + " | " +
           (f.when == Realizations ? "--realizations" : "--repeat, --realizations") + " | " +
           io::markdown_cell(std::string(f.doc)) + " |\n";
  }
  return out;
}

}  // namespace cal
