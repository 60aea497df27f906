#include "datasets/ice_targets.h"

#include <limits>

namespace datasets {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr const char* kField = "IceDescription";

}  // namespace

void IceDescription::validate() const {
  const RangePolicy strict;
  const Range below_zero{-kInf, 0.0, true, true};
  const Range non_negative{0.0, kInf, false, true};
  const Range positive{0.0, kInf, true, true};
  const Range air{0.0, 1000.0, false, true};
  check_input("temperature_C", temperature_C, below_zero, below_zero, kField, strict);
  check_input("salinity_ppt", salinity_ppt, non_negative, non_negative, kField, strict);
  check_input("strain_rate_1_s", strain_rate_1_s, positive, positive, kField, strict);
  if (air_volume_ppt) check_input("air_volume_ppt", *air_volume_ppt, air, air, kField, strict);
}

IceTargets ice_targets(const IceDescription& d) {
  d.validate();
  IceTargets out;
  const RangePolicy policy{d.extrapolate, &out.notes};
  out.notes.push_back(kGenericRelationsNote);

  const double air_ppt = d.air_volume_ppt.value_or(0.0);
  const BrineVolume brine =
      brine_volume(d.temperature_C, d.salinity_ppt, d.brine_formula, air_ppt, policy);
  out.brine_volume_ppt = brine.ppt;
  out.brine_formula = brine.id;
  out.brine_source = brine.source;
  out.notes.push_back("brine volume from " + brine.source + ": " + brine.reason);

  out.total_porosity_ppt = brine.ppt + air_ppt;
  if (!d.air_volume_ppt) {
    out.notes.push_back("no air volume given: total porosity nu_T taken equal to the brine volume");
  }

  out.sigma_c_MPa = compressive_strength_timco_frederking_MPa(
      d.strain_rate_1_s, out.total_porosity_ppt, d.ice_type, policy);
  out.compressive_source = "Timco & Frederking (1990), " + to_string(d.ice_type) + " ice";
  out.sigma_f_MPa = flexural_strength_timco_obrien_MPa(out.brine_volume_ppt, policy);
  out.flexural_source = "Timco & O'Brien (1994)";
  out.notes.push_back("sigma_f of Timco & O'Brien (1994) does not depend on the strain rate");
  out.ratio = out.sigma_c_MPa / out.sigma_f_MPa;

  for (const std::string& note : out.notes) {
    if (note.rfind("extrapolated:", 0) == 0) out.extrapolated = true;
  }
  return out;
}

}  // namespace datasets
