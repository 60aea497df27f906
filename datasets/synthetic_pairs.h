// The synthetic (sigma_c, sigma_f) pairs of datasets/examples/pairs_synthetic.csv: a fixed grid
// of ice states run through ice_targets(). Generated, never hand-typed: `icedem ice --pairs-csv
// PATH` writes the file and tests/test_ice_relations.cpp checks the checked-in copy against it.
#pragma once

#include <string>
#include <vector>

#include "datasets/ice_targets.h"

namespace datasets {

// Temperatures {-1.5, -5, -10, -20} C x salinities {2, 4, 6} ppt, granular ice at 1e-3 1/s
// (the brittle rate of the Bohai tests), no air volume: 12 states, all inside fitted ranges.
std::vector<IceDescription> synthetic_pair_grid();

// The CSV text, byte for byte: header
// id,sigma_c_MPa,sigma_f_MPa,temperature_C,salinity_ppt,strain_rate_1_s,ice_type,
// brine_volume_ppt,brine_formula,source
std::string synthetic_pairs_csv();

}  // namespace datasets
