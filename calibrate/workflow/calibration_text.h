// The words of the calibration result's objects in the text report: the `value` and `lines` of
// the rows of result_fields() (calibration_result.h) whose value is an object, or a composition
// of keys (the reproduce lines). result_report() walks the rows and calls these.
#pragma once

#include <string>

#include "calibrate/workflow/calibration_result.h"
#include "io/text_lines.h"

namespace cal {
// A key's words on its line ("" when it has none in r), unit included: CalibrationText::value, or
// the plain value as result_report writes it.
std::string field_text(const CalibrationField& f, const CalibrationResult& r);
}  // namespace cal

namespace cal::text {

// One value each, on the row's line.
std::string targets(const CalibrationResult& r);         // "bohai-mean (sigma_c 2.56 MPa, ...)"
std::string constraint(const CalibrationResult& r);      // "alpha = 1" | "none"
std::string relative_error(const CalibrationResult& r);  // "sigma_c +0.01 %, ..."
std::string step(const CalibrationResult& r);
std::string first_guess(const CalibrationResult& r);
std::string uncertainty(const CalibrationResult& r);

// Lines of their own.
void parameters(io::TextLines& t, const CalibrationResult& r);
void achieved(io::TextLines& t, const CalibrationResult& r);
void modulus_fit(io::TextLines& t, const CalibrationResult& r);
void sensitivity(io::TextLines& t, const CalibrationResult& r);
void reproduce(io::TextLines& t, const CalibrationResult& r);  // the `icedem run` lines
void packings(io::TextLines& t, const CalibrationResult& r);
void validation(io::TextLines& t, const CalibrationResult& r);
void fresh_seeds(io::TextLines& t, const CalibrationResult& r);
void posterior(io::TextLines& t, const CalibrationResult& r);

}  // namespace cal::text
