// What a calibration produced, and its three documents: the result JSON (`icedem calibrate
// --json`, kept in the result file), the /result record of the HDF5 result file and the text
// report. calibrate() is the whole calibration as a library call: run_calibration(), then the
// forward validation of the fit when asked; the CLI parses flags, calls it and prints.
#pragma once

#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "calibrate/dem/ensemble.h"
#include "calibrate/dem/validate.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/calibration_posterior.h"
#include "calibrate/workflow/journal.h"
#include "calibrate/workflow/modulus_fit.h"
#include "io/json.h"

namespace io {
class TextLines;
}

namespace cal {

struct CalibrationResult {
  CalibrationConfig config;  // the problem as solved
  Targets targets;           // make_targets(config)
  CalibrationOutcome outcome;
  std::optional<ValidationReport> validation;  // forward validation of the fit, when asked
  std::optional<FreshSeedCheck> fresh_seeds;   // ... of an ensemble fit: its fresh samples
  std::string out;                             // the journal's path ("" = none)
  std::optional<ModulusFit> modulus;           // targets.modulus_GPa: the particle E fitted first
  std::optional<CalibrationPosterior> posterior;  // --posterior: around the fit, or the ridge
};

// The output schema of a calibration: the top-level keys of the result document, in its order,
// each with its type, unit, the formats that carry it, when it is there and its meaning. The JSON
// (result_json), the /result attributes of the result file (record_attributes) and the Python
// dict (python/src/calibrate.cpp outcome_dict) walk it; `icedem reference` prints it. A key
// holding an object (the targets, the sensitivity, ...) names its section, which each format
// writes in its own form (Python: NumPy arrays for the matrices).
enum class CalibrationSection {
  Value,  // a plain value: CalibrationField::get
  Targets,
  Constraint,
  Parameters,
  Achieved,
  RelativeError,
  Step,
  NearestReachable,
  FirstGuess,
  ModulusFit,
  Sensitivity,
  Uncertainty,
  Packings,
  History,
  ResultToml,
  Validation,
  FreshSeeds,
  Posterior,
};
using CalibrationValue = std::variant<bool, long long, double, std::string,
                                      std::vector<std::string>, std::vector<double>>;
// How the text report (result_report, calibration_text.cpp) shows a key, in table order: "label
// value unit", the value a bool as yes / no, a number in `format`, a list joined by ", " (a
// value it lacks, NaN or empty, leaves the key out); an object's words come from `value` (one
// line) or `lines` (its own lines). label "": not in the report (the row says where it shows).
struct CalibrationText {
  std::string_view label = {};
  bool title = false;           // on the heading "calibration of ..., constraint ..., method ..."
  bool joins = false;           // on the line above: ", label value"
  const char* format = "%.4g";  // null: the shortest text that reads back as the same double
  std::string (*value)(const CalibrationResult&) = nullptr;
  void (*lines)(io::TextLines&, const CalibrationResult&) = nullptr;
};

// The formats that carry a key (bits).
enum CalibrationFormat : unsigned { kCalJson = 1, kCalPython = 2, kCalRecord = 4 };

struct CalibrationField {
  std::string_view key = {};  // JSON and Python key: the CLI contract, never renamed
  CalibrationSection section = CalibrationSection::Value;
  std::string_view type = {};  // for the reference: "bool", "number", "object", ...
  std::string_view unit = {};
  unsigned formats = kCalJson | kCalPython;
  bool (*present)(const CalibrationResult&) = nullptr;  // null: always there
  bool dem_only = false;  // left out of the Python dict of a user's forward model
  CalibrationValue (*get)(const CalibrationResult&) = nullptr;  // section Value only
  std::string_view when = {};                                   // for the reference
  std::string_view doc = {};
  CalibrationText text = {};
  bool carried_by(CalibrationFormat f) const { return (formats & f) != 0; }
  bool there(const CalibrationResult& r) const { return !present || present(r); }
};
std::span<const CalibrationField> result_fields();

// The output reference (docs/reference.md): a markdown table of the fields.
std::string result_fields_reference();
// ... and the arrays and texts of /result in the result file.
std::string result_arrays_reference();

// The [validate] settings of c as the options of validation_cases().
ValidationOptions validation_options(const CalibrationConfig& c);

// The problem in words, for the log and the report: "bohai-mean (sigma_c 2.56 MPa, sigma_f
// 1.08 MPa)" and "alpha = 1" | "none".
std::string targets_text(const CalibrationConfig& c, const Targets& t);
std::string constraint_text(const CalibrationConfig& c);

// Logs the problem, runs run_calibration() and, with validate and a fit that ran, the forward
// validation of the fit at the [validate] settings of c (validation_cases() after the fit's own
// row); for an ensemble (realizations > 1) the check `icedem validate` makes instead: the fit
// on as many fresh seeds, and the [validate] rows without the time-step fractions. Throws
// io::ConfigError as run_calibration() does. The journal (may be null) is not finished:
// write_result() does that.
CalibrationResult calibrate(const CalibrationConfig& c, const DemForward& forward,
                            JournalFile* journal, bool validate, const CalibrationLog& log = {},
                            const BatchExecutor& executor = {});
// The same on any forward model f: no validation, no run_overrides.
CalibrationResult calibrate(const CalibrationConfig& c, const Forward& f, JournalFile* journal,
                            const CalibrationLog& log = {}, const BatchExecutor& executor = {});

// The result document: the JSON fields of result_fields() that apply to r, in its order.
io::Json result_json(const CalibrationResult& r);
// The calibration file of the result: every key, scene paths absolute, and [fitted].
std::string result_toml(const CalibrationResult& r);
// The kCalRecord fields as the /result attributes: text, a bool as "true" | "false".
std::map<std::string, std::string> record_attributes(const CalibrationResult& r);
// /result of the result file: attributes (feasible, status, method), result_json, result_toml,
// identifiability, and the point, residuals, Jacobians and parameter_sigma as arrays.
ResultRecord result_record(const CalibrationResult& r);
// Finishes the journal with result_record(r).
void write_result(JournalFile& journal, const CalibrationResult& r);
// The text report (`icedem calibrate` without --json): the text of result_fields(), in their
// order (calibrate/workflow/calibration_text.cpp).
std::string result_report(const CalibrationResult& r);

// achieved / target - 1 of each target, and of the ratio two strength targets imply: the keys
// and values of relative_error, in its order.
std::vector<std::pair<std::string, double>> relative_errors(const CalibrationResult& r);

}  // namespace cal
