// The defaults of the optimiser settings, once: the calibration file's [method] keys
// (CalibrationConfig, whose schema rows write them into examples/calibrate.toml and the key
// reference), the options of the library's solvers (FitOptions, ScalingOptions) and the help of
// `icedem calibrate` all start from these.
#pragma once

namespace cal::method_defaults {

inline constexpr int kMaxEvaluations = 20;     // forward points (compression + bending pairs)
inline constexpr double kRelTolerance = 0.01;  // every relative error below this: converged
inline constexpr double kFdStep = 0.05;  // central-difference step, unit box (above the jumps)
inline constexpr double kSecantMinStep = 0.02;  // scaling: shortest step that estimates a slope
inline constexpr int kThreads = 2;              // points side by side in difference stencils
inline constexpr int kSeed = 1;                 // stochastic global methods
inline constexpr double kInitialStep = 0.15;    // NLopt local methods' first step, unit box
inline constexpr double kGlobalShare = 0.6;     // global methods: share of the budget before polish
inline constexpr int kRestarts = 3;      // NLopt local methods: restarts after a natural stop
inline constexpr double kScatter = 0.1;  // relative 1-sigma scatter of each target

// The method of three targets (sigma_c, sigma_f, sigma_confined) with nothing fixed when the file
// names the default, scaling (Eqs. 12-14 are a root find in one shape parameter). BOBYQA reached
// the twin of tests/test_calibrate_confined.cpp in 24 forward points, ceres-lm in 41;
// ceres-surrogate in 14, but it stopped short on 5 of 6 such twins where BOBYQA reached 3
// (docs/calibration.md 1).
inline constexpr const char* kThreeTargetMethod = "bobyqa";

}  // namespace cal::method_defaults
