// `icedem study resolution` (apps/study_resolution.cpp): one calibration per resolution h / D
// (study::run_resolution), printed as tables, as CSV or as JSON.
#pragma once

#include <string>

#include "study/resolution.h"

namespace app {

struct ResolutionArgs : study::ResolutionOptions {
  std::string csv;
  bool quiet = false;
  bool json = false;
};

// Calibrates at each size, prints the fits, a size law per free parameter and the transfer check
// (or their JSON object); bad input is study::run_resolution's.
void resolution_study(const ResolutionArgs& a);

}  // namespace app
