// The output schema of the keys `icedem run --repeat N` and `--realizations N` add after the
// run's own fields (io/result_fields.h): one row per key, with its unit, when it is there, its
// meaning and its words in the summary. The JSON (add_ensemble_keys, also Python's dict), the
// summary line (ensemble_text) and docs/reference.md (ensemble_fields_reference) walk it.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "calibrate/dem/ensemble.h"
#include "calibrate/dem/run_ensemble.h"
#include "io/json.h"

namespace cal {

// The runs of one ensemble command, as its keys read them.
struct EnsembleRuns {
  RunEnsembleOptions options;
  std::vector<double> values_MPa;  // each run's peak stress, in seed order
  EnsembleStats stats;             // of values_MPa
  double sd = 0;                   // stats.sd, 0 for one run
};
EnsembleRuns ensemble_runs(const std::vector<dem::Result>& runs, const RunEnsembleOptions& o);

// Where a key is: at the top level of the run's JSON object, inside its "repeat" object, or in
// the summary only (a figure people read in another unit, as a CV in %).
enum class EnsembleObject { Top, Repeat, SummaryOnly };
// When it is there: with realizations > 1, or with more than one run (either flag).
enum class EnsembleWhen { Realizations, Runs };

using EnsembleValue = std::variant<double, long long, std::vector<double>>;

struct EnsembleField {
  std::string_view key;
  EnsembleObject object = EnsembleObject::Top;
  EnsembleWhen when = EnsembleWhen::Runs;
  std::string_view unit = {};
  EnsembleValue (*get)(const EnsembleRuns&) = nullptr;
  std::string_view doc = {};
  std::string_view label = {};  // its words in the summary line; "": not in it
  const char* format = "%.4g";  // a number's printf format there
  bool there(const EnsembleRuns& e) const {
    return when == EnsembleWhen::Realizations ? e.options.ensemble() : e.values_MPa.size() > 1;
  }
};
std::span<const EnsembleField> ensemble_fields();

// The summary line of an ensemble ("  seeds 3, mean ... MPa, ..."); "" for one run.
std::string ensemble_text(const EnsembleRuns& e);

// The output reference (docs/reference.md): a markdown table of the keys.
std::string ensemble_fields_reference();

}  // namespace cal
