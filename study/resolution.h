// The resolution study (`icedem study resolution`, icedem.study("resolution")): the same targets
// calibrated at several resolutions h / D (spheres across each test's shorter section side,
// [scenes] spheres_across), so that a user can read off the micro-parameters for the particle
// size their own model uses (docs/calibration.md section 9). Per size: the fit, what it reached
// and its cost; then a size law of each free parameter in D / h, and the transfer check: the
// first size's fit run at every other size.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "calibrate/workflow/calibration_config.h"
#include "io/json.h"

namespace study {

struct ResolutionOptions {
  std::string calibration;  // calibration file ("" = the built-in defaults)
  std::string target;       // bohai-mean | bohai-max, replacing the file's targets
  double sigma_c = 0, sigma_f = 0;
  std::string compression, bending;  // base run files ("" = the calibration file's)
  std::vector<double> spheres_across = {10, 15, 20};
  std::vector<std::string> set;  // overrides of both run files
  int max_evaluations = 0;       // 0: the calibration file's budget
  int realizations = 0;          // 0: the calibration file's (scenes.realizations)
  std::string journals;  // "" = none; else each size's journal PREFIX_hD<N>.h5, resumed if there
  // Every size starts by the calibration file's own start rule (Eqs. 12-14 by default); false:
  // each size after the first starts at the previous size's fit (`--cold-starts` sets it).
  bool cold_starts = false;
  std::function<void(const std::string& label)> on_size;  // a size's calibration starts
  cal::CalibrationLog log;                                // its progress lines
  cal::DemForward::PackingProgress packing;  // its packings' trials (cal::scene_packing_lines)
};

struct SizeFit {
  double across = 0;               // h / D
  double d_c_mm = 0, d_b_mm = 0;   // the diameters it gives the two tests [mm]
  bool from_previous_fit = false;  // started at the previous size's fit (not cold_starts)
  cal::CalibrationOutcome outcome;
};

// Where a size's calibration started: "previous_fit", else the start rule it ran
// ("scaling", "paper", "initial").
std::string start_name(const SizeFit& f);

// p = p_inf (1 + k D / h) of one free parameter, least squares in p.
struct ParameterLaw {
  std::string name;
  double p_inf = 0, k = 0, r2 = 0, max_relative_residual = 0;
};

// The first size's fit run at another size: strength / target - 1 (NaN without that target),
// and the gap the sigma_n^b ratio predicts, sigma_n^b(first) / sigma_n^b(size) - 1.
struct TransferRow {
  double across = 0;
  double sigma_c_MPa = 0, gap_c = 0, sigma_f_MPa = 0, gap_f = 0, predicted_gap = 0;
  bool from_calibration = false;  // the size's calibration had run that point: not run again
};

struct ResolutionReport {
  std::vector<double> spheres_across;
  std::vector<SizeFit> fits;  // in the order given
  std::vector<ParameterLaw> laws;
  std::vector<TransferRow> transfer;
};

// Calibrates at each size, fits the laws and runs the transfer check. Bad input (no sizes, no
// targets, a bad calibration file or override) is an io::ConfigError beginning
// "study resolution: "; a journal of another problem an io::TableMismatch.
ResolutionReport run_resolution(const ResolutionOptions& o);

// Keys: spheres_across, fits [{spheres_across, d_compression_mm, d_bending_mm, sigma_n_MPa,
// alpha, mu_b, sigma_c_MPa, sigma_f_MPa, status, evaluations, wall_s, start}], laws [{parameter,
// p_inf, k, r2, max_relative_residual}], transfer [{spheres_across, sigma_c_MPa, gap_c,
// sigma_f_MPa, gap_f, predicted_gap, from_calibration}] (gaps as fractions).
io::Json resolution_json(const ResolutionReport& r);

// The fits as CSV (`--csv`).
std::string resolution_csv(const ResolutionReport& r);

}  // namespace study
