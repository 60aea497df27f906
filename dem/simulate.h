// The forward function: the one coupling point between the DEM kernel and everything else
// (CLI, sweeps, calibration). Pure and thread-safe: no globals; runs may go side by side.
#pragma once

#include <atomic>
#include <functional>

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
  const std::atomic<bool>* cancel = nullptr;      // set to true to stop the run
};

// Throws ParameterError on invalid parameters (before any work); every other outcome,
// divergence included, is a Status in the Result.
Result simulate(const Scene& scene, const Material& material, const RunOptions& options,
                const Hooks& hooks = {});

}  // namespace dem
