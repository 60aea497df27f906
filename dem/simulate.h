// The forward function: the one coupling point between the DEM kernel and everything else
// (CLI, sweeps, calibration). Pure and thread-safe: no globals; runs may go side by side.
#pragma once

#include <atomic>
#include <functional>

#include "dem/packing_progress.h"
#include "dem/params.h"
#include "dem/result.h"

namespace dem {

struct Progress {
  Step step;
  Real time;          // [s]
  Real displacement;  // tool displacement [m]
  Real stress;        // current stress [Pa]
  Real peak_stress;   // running peak [Pa]
  Index broken;       // bonds broken so far
};

struct Hooks {
  std::function<void(const Progress&)> progress;  // called about every progress_interval_s
  double progress_interval_s = 1.0;
  PackingHook packing;  // a random packing's trials, as its bisection runs (setup, before step 0)
  const std::atomic<bool>* cancel = nullptr;  // set to true to stop the run
};

// The factor on a scene's tool speeds for this material: 1 for SpeedScaling::None; for
// SpeedScaling::Material, what keeps v sqrt(E rho) / sigma_n^b at its value for the reference
// material of Table 1 (E = 1 GPa, rho = 920 kg/m^3, sigma_n^b = 0.74 MPa), where the speeds
// were validated as quasi-static (docs/model.md 5.7).
Real tool_speed_factor(const Scene& scene, const Material& material);

// Throws ParameterError on invalid parameters (before any work); every other outcome,
// divergence included, is a Status in the Result.
Result simulate(const Scene& scene, const Material& material, const RunOptions& options,
                const Hooks& hooks = {});

}  // namespace dem
