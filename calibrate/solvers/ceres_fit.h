// Ceres adapter: Levenberg-Marquardt on the residual vector in the unit box. The Jacobian is
// our own central difference with a step sized above the DEM's jumps (FitOptions::fd_step),
// its 2k stencil points run as one parallel batch; Ceres' NumericDiffCostFunction would take
// a step relative to |u| (zero at a bound) and run the stencil serially. A rejected point
// makes the cost function return false; an IterationCallback ends the solve once every
// residual is within tolerance or the budget is spent.
#pragma once

#include <string>

#include "calibrate/problem/objective.h"
#include "calibrate/solvers/fit.h"

namespace cal {

// Runs "ceres-lm" from the space's initial point and returns why it stopped ("converged",
// "max_evaluations", or "ceres: <summary message>"). The best point is the objective's.
Stop run_ceres_lm(Objective& objective, const FitOptions& options);

// Runs "ceres-surrogate": a trust region on a linear model of the residuals fitted to the
// evaluations so far (one forward run per iteration, plus one now and then to keep the
// model's points spread), each step found by Ceres' LM on the model. Returns why it stopped.
Stop run_ceres_surrogate(Objective& objective, const FitOptions& options);

}  // namespace cal
