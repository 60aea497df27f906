// The loading tool's pace (docs/model.md 5.7): the factor on the scene's loading speed at each
// step. "two_speed": the approach speed until a bond softens, then the loading speed.
// "balanced": the same approach, then the loading speed lowered, when needed, so that the
// unbalanced force ratio R = sum_i |F_i| / P stays at or below a bound R*: the tool moves at
// min(1, R* / R) of the loading speed. sum_i |F_i| bounds how far the force carried across any
// section of the sample can be from the load P measured at the tool, so R is the relative error
// of P as a reading of the sample's own resistance. It is the servo-controlled loading rate of
// quasi-static DEM tests (Cundall and Strack 1979; the "unbalanced force" of PFC and YADE).
// "paced": the approach at a speed that lets the load grow by a fixed fraction f of itself per
// period T = 2 pi sqrt(M delta / P) of the loaded sample, v = f delta / T, kept between the
// loading and the approach speeds; then the balanced loading. A constant speed loads the start
// fastest against the sample's own time (an impact at first contact) and the part near the
// peak slowest; a constant f keeps the inertial part of P the same small fraction throughout.
// All three may taper the approach: its excess over the loading speed falls linearly from all
// of it to none as the bond utilization u (Simulation::bond_utilization, 1 at the first
// softening) grows from u_a to u_b, so that the tool reaches the first damage at the loading
// speed, slowed down smoothly (an abrupt change rings), instead of at the approach's.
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

// The paced approach's speed f delta / T = f / (2 pi) sqrt(P delta / M) for the load P [N] at
// the tool displacement delta [m] of a sample of mass M [kg]; 0 while P or delta is not
// positive (no stiffness to time) [m/s].
Real paced_speed(Real rate_per_period, Real load, Real displacement, Real mass);

// The taper's share of the approach's excess speed at the bond utilization u: 1 up to u_a
// (`from`), 0 from u_b (`to`) on, (u_b - u) / (u_b - u_a) between; a step at u_b when
// u_a = u_b [-].
Real approach_taper(Real utilization, Real from, Real to);

// What the pacer is told at construction: the scene's speeds and bounds.
struct PacerSettings {
  LoadingProtocol protocol = LoadingProtocol::TwoSpeed;
  Real loading_speed = 0, approach_speed = 0;  // [m/s]
  Real unbalanced_ratio = 0;                   // R* of "balanced" and "paced" [-]
  Real rate_per_period = 0;                    // f of "paced" [-]
  Real sample_mass = 0;                        // M of "paced" [kg]
  Real taper_from = 1, taper_to = 1;           // u_a, u_b of the taper; 1, 1: none [-]
};

class LoadingPacer {
 public:
  explicit LoadingPacer(const PacerSettings& settings) : set_(settings) {}

  // The tool speed factor for the next step of `run`, whose loading tool carries `load` [N] at
  // the displacement `displacement` [m].
  Real factor(const Simulation& run, Real load, Real displacement);

 private:
  // R and the bond utilization are evaluated every this many steps (a pass over the particles
  // or the bonds); the factor and the taper hold between.
  static constexpr Step kEvery = 8;
  Real approach_factor(Real load, Real displacement) const;
  PacerSettings set_;
  Real factor_ = 1;
  Real taper_ = 1;  // approach_taper() at the last evaluation
};

}  // namespace dem
