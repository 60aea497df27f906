// What a calibration produced, and its three documents: the result JSON (`icedem calibrate
// --json`, kept in the result file), the /result record of the HDF5 result file and the text
// report. calibrate() is the whole calibration as a library call: run_calibration(), then the
// forward validation of the fit when asked; the CLI parses flags, calls it and prints.
#pragma once

#include <optional>
#include <string>

#include "calibrate/dem/ensemble.h"
#include "calibrate/dem/validate.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/calibration_posterior.h"
#include "calibrate/workflow/journal.h"
#include "calibrate/workflow/modulus_fit.h"
#include "io/json.h"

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

// The result document: verdict, targets, constraint, parameters, achieved strengths, errors,
// counts and wall times, sensitivity and uncertainty, run_overrides, validation, out.
io::Json result_json(const CalibrationResult& r);
// The calibration file of the result: every key, scene paths absolute, and [fitted].
std::string result_toml(const CalibrationResult& r);
// /result of the result file: attributes (feasible, status, method), result_json, result_toml,
// identifiability, and the point, residuals, Jacobians and parameter_sigma as arrays.
ResultRecord result_record(const CalibrationResult& r);
// Finishes the journal with result_record(r).
void write_result(JournalFile& journal, const CalibrationResult& r);
// The text report (`icedem calibrate` without --json).
std::string result_report(const CalibrationResult& r);

}  // namespace cal
