// The options `icedem invert` and `icedem table` share: the scenes, the constraint that leaves
// one shape parameter free, and the grid of the response table over it
// (calibrate/workflow/response_table.h). Both commands read them the same way, so a table built
// by `icedem table` has the grid `icedem invert` would build with the same flags.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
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

// What differs between the commands: how the forward is made from the calibration (empty:
// cal::make_forward; invert adds the confined prism for rows that have a confined strength),
// whether constraint none is accepted (invert: every row fixes all three parameters), and the
// refusal of a calibration file's sigma_confined target.
struct TableRules {
  std::function<cal::DemForward(cal::CalibrationConfig& c)> make;
  bool free_allowed = false;
  std::string free_hint;  // what else would fix the parameters, for the refusal of none
  std::string confined_target =
      "a response table is of (sigma_c, sigma_f); a confined target "
      "is calibrate's";
};

// The calibration with the flags on top, its constraint resolved and its scenes parsed once
// (forward), and the grid the constraint and the flags give. command: the message prefix.
// Throws Exit(kExitBadInput) naming the file, key or flag.
struct TableSetup {
  cal::CalibrationConfig c;
  std::optional<cal::DemForward> forward;
  cal::TableGrid grid;
};
void load_table_setup(const TableArgs& a, const std::string& command, const TableRules& rules,
                      TableSetup& s);

}  // namespace app
