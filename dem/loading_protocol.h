// The loading tool's pace (docs/model.md 5.7): the factor on the scene's loading speed at each
// step. "two_speed": the approach speed until a bond softens, then the loading speed.
// "balanced": the same approach, then the loading speed lowered, when needed, so that the
// unbalanced force ratio R = sum_i |F_i| / P stays at or below a bound R*: the tool moves at
// min(1, R* / R) of the loading speed. sum_i |F_i| bounds how far the force carried across any
// section of the sample can be from the load P measured at the tool, so R is the relative error
// of P as a reading of the sample's own resistance. It is the servo-controlled loading rate of
// quasi-static DEM tests (Cundall and Strack 1979; the "unbalanced force" of PFC and YADE).
#pragma once

#include <vector>

#include "dem/params.h"
#include "dem/types.h"

namespace dem {

class Simulation;

// sum_i |F_i| / load: the particles' out-of-balance forces against the load P [-]; 0 when the
// load is not positive (no load to compare with).
Real unbalanced_force_ratio(const std::vector<Vec3>& force, Real load);

// The balanced protocol's speed factor min(1, bound / ratio) in (0, 1]; 1 for a non-finite
// ratio [-].
Real balanced_speed_factor(Real ratio, Real bound);

class LoadingPacer {
 public:
  // approach_factor: approach speed / loading speed; bound: R* of "balanced" [-].
  LoadingPacer(LoadingProtocol protocol, Real approach_factor, Real bound)
      : protocol_(protocol), approach_factor_(approach_factor), bound_(bound) {}

  // The tool speed factor for the next step of `run`, whose loading tool carries `load` [N].
  Real factor(const Simulation& run, Real load);

 private:
  // R is evaluated every this many steps (a pass over the particles); the factor holds between.
  static constexpr Step kEvery = 8;
  LoadingProtocol protocol_;
  Real approach_factor_, bound_;
  Real factor_ = 1;
};

}  // namespace dem
