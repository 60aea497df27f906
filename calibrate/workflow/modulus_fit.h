// The elastic modulus as a calibration target: a pre-step that fits the particle modulus
// (material.E_GPa of both run configurations) so that the compression test's modulus, gauged
// inside the sample (dem::Result::sample_modulus), matches the target; the strengths are then
// calibrated at that E.
//
// In the linear elastic range every stiffness of the model (bonds, tools) is proportional to
// the particle E at a fixed geometry and stiffness ratio, so the sample modulus is too: one run
// fixes E and a second confirms it. With loading_speed_scaling = "material" (docs/model.md 5.7)
// the strengths do not move with E; with "none" they do, through the loading rate, and are
// fitted at the E found here.
#pragma once

#include <string>
#include <vector>

#include "calibrate/workflow/calibration_config.h"
#include "io/json.h"

namespace cal {

struct ModulusRun {
  double particle_E_GPa = 0;      // material E of the run
  double sample_modulus_GPa = 0;  // the compression test's modulus, gauged inside the sample
};

struct ModulusFit {
  double target_GPa = 0;
  double particle_E_GPa = 0;      // the fitted material E
  double sample_modulus_GPa = 0;  // measured at it
  bool converged = false;         // within the calibration's rel_tolerance
  std::vector<ModulusRun> runs;   // in order
  double wall_s = 0;
};

// The override that carries the fitted E into both run configurations.
std::string modulus_override(double particle_E_GPa);

// Fits c's particle E to c.modulus_GPa (> 0) from the base's E: E <- E target / measured, then
// the secant through the last two runs in log-log, at most max_runs compression runs at the base's
// own bond strengths (each a typed edit of forward, which is make_forward(c)); each run is logged.
// Then replaces any material.E_GPa override of c.set by the fitted one (the forward made from c
// afterwards runs at it). Throws io::ConfigError when a run does not complete.
ModulusFit fit_particle_modulus(CalibrationConfig& c, const DemForward& forward,
                                const CalibrationLog& log = {}, int max_runs = 6);
// The same on make_forward(c).
ModulusFit fit_particle_modulus(CalibrationConfig& c, const CalibrationLog& log = {},
                                int max_runs = 6);

// The outcome's verdict with the modulus: a sentence on it appended to the reason, and
// feasible = false when it missed its target.
void add_modulus_verdict(const ModulusFit& fit, CalibrationOutcome& outcome);

// {"target_GPa", "particle_E_GPa", "sample_modulus_GPa", "relative_error", "converged",
//  "runs": [{"particle_E_GPa", "sample_modulus_GPa"}, ...], "wall_s"}
io::Json modulus_json(const ModulusFit& fit);

}  // namespace cal
