// What one forward run returns: the measurement, its curve, the break record and (on request)
// particle snapshots. Plain data; SI units.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "dem/types.h"

namespace dem {

enum class Status {
  Ok,         // the measurement is complete (peak passed and load fell below the stop fraction)
  NoPeak,     // displacement or step limit reached before the stop rule fired
  Diverged,   // the integration blew up; message names the step
  Refused,    // the run was not started (e.g. a step above the critical one)
  Cancelled,  // stopped from outside
};
const char* to_string(Status s);

enum class BreakMode : std::int8_t { Tension = 0, Shear = 1 };

struct BreakEvent {
  Step step;
  Real time;  // [s]
  BreakMode mode;
  Index bond;
  Vec3 position;  // bond centre at breakage [m]
};

// Load curve sampled every RunOptions::curve_every steps.
struct Curve {
  std::vector<Real> time;          // [s]
  std::vector<Real> displacement;  // tool displacement [m]
  std::vector<Real> force;         // reaction on the moving tool [N]
  std::vector<Real> stress;        // Eq. 10 or Eq. 11 [Pa]
  std::vector<Real> strain;        // axial strain (compression) or 0 (bending) [-]
  // Compression: the strain gauged inside the sample (dem/strain_gauge.h); bending: empty [-].
  std::vector<Real> sample_strain;
};

struct Snapshot {
  Step step;
  Real time;                   // [s]
  std::vector<Vec3> position;  // [m]
  std::vector<Vec3> velocity;  // [m/s]
  std::vector<Real> damage;    // per particle: mean damage of its bonds, broken = 1 [-]
};

struct Result {
  Status status = Status::Refused;
  std::string message;    // empty when Ok
  Step failed_step = -1;  // step at which a divergence was detected
  // First step at which the loading tool lost all contact with a sample that had started to
  // soften, before any bond broke, when the peak came after it: the sample slid away on the
  // other tools (a bending beam on frictionless tools can slide along its length) and
  // the peak is a re-contact artefact, not a strength; `warning` says so. -1: not so.
  Step contact_lost_step = -1;
  std::string warning;  // empty unless the measurement is suspect (see above)
  // The first softening of a bond, which ends the approach (docs/model.md 5.7): its step (-1:
  // no bond softened) and the loading tool's speed over that step [m/s].
  Step softening_step = -1;
  Real softening_speed = 0;
  std::string scene;  // "compression" or "bending"

  Real peak_force = 0;          // P_max [N]
  Real peak_stress = 0;         // sigma_c (Eq. 10) or sigma_f (Eq. 11) [Pa]
  Real strain_at_peak = 0;      // compression: displacement / H1 [-]
  Real deflection_at_peak = 0;  // tool displacement at peak [m]
  Real modulus = 0;  // compression: E from the initial slope [Pa]; bending: P/delta [N/m]
  // Compression: E from the same part of the curve against the strain gauged inside the sample
  // (dem/strain_gauge.h), which the tool springs do not soften [Pa]; bending: 0.
  Real sample_modulus = 0;

  // Bending: the support span of Eq. 11, the whole number of D nearest the one asked for [m].
  Real span = 0, span_requested = 0;
  // The largest net force of all the tools across the loading direction up to the peak, over
  // P_max [-]. Bending: along the beam (a sample mirror-symmetric about mid-span feels none),
  // and separately across its width (transverse; a lattice not symmetric across the width
  // feels some); compression: all of it, transverse NaN.
  Real max_horizontal_reaction_fraction = 0;
  Real max_transverse_reaction_fraction = std::numeric_limits<Real>::quiet_NaN();
  // Where the bonds broke up to the peak (breaks at or before the peak's step). Bending: the
  // fraction of them in the tension half (below the neutral axis, which moves down with the
  // nose) within one beam height of mid-span, NaN if none broke. Compression: how many lie
  // within one D of a platen, up to the peak and over the whole run.
  Index breaks_before_peak = 0;
  Real tension_zone_break_fraction = std::numeric_limits<Real>::quiet_NaN();
  Index breaks_near_platens_before_peak = 0, breaks_near_platens = 0;
  // The section the stress divides by: its rule ("nominal" | "envelope" | "tributary") and
  // sides (compression: a1 x a2 of the loaded face; bending: b1 x h1) [m].
  std::string section;
  Real section_width = 0, section_height = 0;
  // The tool speeds of this run, after the loading-rate scaling and the approach cap [m/s].
  Real loading_speed = 0, approach_speed = 0;
  // Confined compression (dem/servo.h, docs/model.md 5.8), NaN without confinement: the mean
  // stress of the four side plates and the stress they were driven to, at the peak [Pa]; the
  // servo's error, the largest |plate stress - target| of any plate at any step of the axial
  // loading up to the peak, over the target at the peak [-].
  Real confining_stress_at_peak = std::numeric_limits<Real>::quiet_NaN();
  Real confining_target_at_peak = std::numeric_limits<Real>::quiet_NaN();
  Real servo_error = std::numeric_limits<Real>::quiet_NaN();

  Index particles = 0, bonds = 0;
  // The bonded sample (dem/random_packing.h): porosity in the nominal box, bonds per sphere,
  // deviatoric fabric of the bond directions.
  Real porosity = 0, coordination = 0, fabric_anisotropy = 0;
  // A random packing's mean bonds per sphere against the distance of its centre from the nearest
  // wall of its box, in bins of D / 2 from the wall to the middle (empty for a lattice).
  std::vector<Real> coordination_by_wall;
  // A random packing's solid fraction in its box and beyond 2 D from every wall (NaN for a
  // lattice, or a box with no such interior), and its bisection (dem/random_packing.h): the
  // draw fraction reached, the quenches tried, the FIRE iterations of all of them.
  Real solid_fraction = std::numeric_limits<Real>::quiet_NaN();
  Real interior_solid_fraction = std::numeric_limits<Real>::quiet_NaN();
  Real packing_draw_fraction = std::numeric_limits<Real>::quiet_NaN();
  Index packing_trials = 0;
  long long packing_fire_iterations = 0;
  Index broken_tension = 0, broken_shear = 0;
  // Of broken_shear, the bonds softened in tension and stretched when they failed in shear
  // (docs/model.md 2.2): tension-driven breaks that the shear criterion finished.
  Index broken_shear_softened = 0;
  Step steps = 0;
  Real dt = 0, dt_critical = 0;  // [s]
  Real wall_s = 0;               // wall-clock time [s]

  // Energy account at the end [J]: work of the tools, kinetic, bond strain, damped.
  Real work_input = 0, kinetic_energy = 0, strain_energy = 0;

  Curve curve;
  std::vector<BreakEvent> breaks;
  std::vector<Real> radius;  // per particle [m], for snapshots
  std::vector<Snapshot> snapshots;
};

}  // namespace dem
