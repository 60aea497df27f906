// `icedem study resolution` (apps/study_resolution.cpp): one calibration per resolution h / D.
#pragma once

#include <string>
#include <vector>

namespace app {

struct ResolutionArgs {
  std::string calibration;  // calibration file ("" = the built-in defaults)
  std::string target;       // bohai-mean | bohai-max, replacing the file's targets
  double sigma_c = 0, sigma_f = 0;
  std::string compression, bending;  // base run files ("" = the calibration file's)
  std::vector<double> spheres_across = {10, 15, 20};
  std::vector<std::string> set;  // overrides of both run files
  int max_evaluations = 0;       // 0: the calibration file's budget
  int realizations = 0;          // 0: the calibration file's (scenes.realizations)
  std::string csv;
  std::string journals;  // "" = none; else each size's journal PREFIX_hD<N>.h5, resumed if there
  bool quiet = false;
};

// Calibrates at each size, prints the fits, a size law per free parameter and the transfer check;
// throws Exit (kExitBadInput) for bad input.
void resolution_study(const ResolutionArgs& a);

}  // namespace app
