// The options `icedem invert` and `icedem table` share: the scenes, the constraint that leaves
// one shape parameter free, and the grid of the response table over it
// (calibrate/workflow/response_table.h). Both commands read them the same way, so a table built
// by `icedem table` has the grid `icedem invert` would build with the same flags.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/response_table.h"

namespace app {

struct TableArgs {
  std::string calibration;  // optional calibration file: scenes, set, constraint, bounds
  std::string constraint;   // alpha=V | mu_b=V; "" = the calibration's (auto)
  std::vector<double> range;
  int points = 6;
  double reference_sigma_n = 0;  // [MPa]; 0 = the command's default
  std::string compression, bending;
  std::vector<std::string> set;
  std::string section;
  int realizations = 0;  // 0: the calibration file's
};

// --calibration, --constraint, --range, --reference-sigma-n, --compression, --bending, --set,
// --section, --realizations (the grid's point count is each command's own flag).
void add_table_options(CLI::App* cmd, TableArgs& a);

// The calibration with the flags on top, its constraint resolved and its scenes parsed once
// (forward), and the grid the constraint and the flags give. command: the message prefix.
// Throws Exit(kExitBadInput) naming the file, key or flag.
struct TableSetup {
  cal::CalibrationConfig c;
  std::optional<cal::DemForward> forward;
  cal::TableGrid grid;
};
void load_table_setup(const TableArgs& a, const std::string& command, TableSetup& s);

}  // namespace app
