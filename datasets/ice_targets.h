// From a description of the ice (temperature, salinity, strain rate, crystal type) to the
// strengths a DEM could be calibrated to, by the generic relations of ice_relations.h. One
// computation shared by `icedem ice` and `icedem calibrate --ice`. These are generic published
// relations, NOT fits to Bohai Sea ice: the Bohai statistics are in bohai.h.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "datasets/ice_relations.h"

namespace datasets {

// The first note of every IceTargets, and what `icedem ice` says plainly.
inline constexpr const char* kGenericRelationsNote =
    "generic published relations (Timco & Frederking 1990, Timco & O'Brien 1994), not fits to "
    "Bohai Sea ice";

struct IceDescription {
  double temperature_C = -5.0;           // ice temperature [C]
  double salinity_ppt = 4.0;             // bulk ice salinity [ppt]
  double strain_rate_1_s = 1e-3;         // axial strain rate of the compression test [1/s]
  IceType ice_type = IceType::Granular;  // granular needs no loading direction
  std::optional<double> air_volume_ppt;  // none: total porosity taken equal to brine volume
  BrineFormula brine_formula = BrineFormula::Auto;
  bool extrapolate = false;  // compute outside the fitted ranges (and say so in the notes)

  // The physical domain only (T < 0 C, S >= 0, strain rate > 0, 0 <= air < 1000 ppt); the
  // relations check their fitted ranges. Throws RangeError naming field, value and range.
  void validate() const;
};

struct IceTargets {
  double sigma_c_MPa = 0.0;         // uniaxial compressive strength [MPa]
  double sigma_f_MPa = 0.0;         // flexural strength [MPa]
  double ratio = 0.0;               // sigma_c / sigma_f [-]
  double brine_volume_ppt = 0.0;    // nu_b [ppt]
  double total_porosity_ppt = 0.0;  // nu_T = nu_b + air volume [ppt]
  std::string brine_formula;        // id of the brine relation used (BrineVolume::id)
  std::string brine_source;         // its citation, "Frankenstein & Garner (1967)"
  std::string compressive_source;   // "Timco & Frederking (1990), granular ice"
  std::string flexural_source;      // "Timco & O'Brien (1994)"
  bool extrapolated = false;        // some input lay outside a fitted range
  std::vector<std::string> notes;   // assumptions and extrapolations, one sentence each
};

// Throws RangeError for inputs outside the physical domain, or outside a fitted range unless
// description.extrapolate.
IceTargets ice_targets(const IceDescription& description);

}  // namespace datasets
