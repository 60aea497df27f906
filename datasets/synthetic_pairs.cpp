#include "datasets/synthetic_pairs.h"

#include <cstdio>

namespace datasets {

std::vector<IceDescription> synthetic_pair_grid() {
  std::vector<IceDescription> grid;
  for (double temperature_C : {-1.5, -5.0, -10.0, -20.0}) {
    for (double salinity_ppt : {2.0, 4.0, 6.0}) {
      IceDescription d;
      d.temperature_C = temperature_C;
      d.salinity_ppt = salinity_ppt;
      d.strain_rate_1_s = 1e-3;
      d.ice_type = IceType::Granular;
      grid.push_back(d);
    }
  }
  return grid;
}

std::string synthetic_pairs_csv() {
  std::string csv =
      "id,sigma_c_MPa,sigma_f_MPa,temperature_C,salinity_ppt,strain_rate_1_s,ice_type,"
      "brine_volume_ppt,brine_formula,source\n";
  int id = 0;
  for (const IceDescription& d : synthetic_pair_grid()) {
    const IceTargets t = ice_targets(d);
    // Fixed precision so that the file is reproducible byte for byte.
    char row[256];
    std::snprintf(row, sizeof row, "syn-%02d,%.4f,%.4f,%g,%g,%g,%s,%.2f,%s,%s\n", ++id,
                  t.sigma_c_MPa, t.sigma_f_MPa, d.temperature_C, d.salinity_ppt, d.strain_rate_1_s,
                  to_string(d.ice_type).c_str(), t.brine_volume_ppt, t.brine_formula.c_str(),
                  "synthetic: generic relations via icedem ice, not measured");
    csv += row;
  }
  return csv;
}

}  // namespace datasets
