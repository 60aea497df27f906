// NLopt adapters: derivative-free local methods on the unit box, and global methods followed
// by a BOBYQA polish from the global best. A rejected point (failed forward run) becomes a
// finite penalty, never a NaN; when every point so far failed, or the tolerance is met, or the
// budget is spent, the objective throws nlopt::forced_stop, which NLopt's C++ wrapper turns
// into a clean stop. COBYLA gets the minimax form (min t, |r_i| <= t) that suits its linear
// models; a local method that stops on its own is restarted from the best point while that
// pays (FitOptions::restarts), since a staircase response traps a shrunken trust region.
// "multistart" (ours, not NLopt's) evaluates a population (the start and a Latin hypercube) as
// one batch, then runs BOBYQA from its best members in turn: the method whose batches are worth
// spreading over MPI ranks.
#pragma once

#include <string>

#include "calibrate/problem/objective.h"
#include "calibrate/solvers/fit.h"

namespace cal {

// Runs the method from the space's initial point (global methods: over the whole box) and
// returns why it stopped (its words: "converged", "max_evaluations", "xtol", "every forward run
// failed", "nlopt: <error>"; global methods name both stages). The best point is the objective's.
Stop run_nlopt(Objective& objective, const FitOptions& options);

}  // namespace cal
