// `icedem invert` rows that give a confined strength (the pairs table's optional
// sigma_confined_MPa column): three strengths fix the three bond parameters, so such a row is no
// pair for the 1-D table of calibrate/workflow/invert.h but a three-target calibration of its
// own (constraint none, BOBYQA by default: docs/model.md 5.8), its forward runs going through the
// inversion's executor (its threads, MPI ranks and run journal) beside the table's. Rows without
// it go the table path as before.
#pragma once

#include <vector>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/calibration_posterior.h"
#include "calibrate/workflow/invert.h"

namespace cal {

// The calibration of a row with a confined strength: c's bounds, budget, tolerance, method and
// scenes with the row's three strengths as the only targets (no dataset, ratio or modulus) and
// nothing fixed; threads as the inversion's.
CalibrationConfig confined_row_config(const CalibrationConfig& c, const MeasuredPair& pair,
                                      int threads);

// The inversion of pairs, rows with a confined strength calibrated with three targets on
// forward (which must have the confined scene when any row has one), the others by invert().
// Rows in pairs order; the counts, evaluations and wall time over both. executor: where every
// forward run goes (empty: thread_executor(forward) with o.threads points at once).
// table: a stored response table for the table rows (invert()'s).
InvertReport invert_rows(const CalibrationConfig& c, const DemForward& forward,
                         const std::vector<MeasuredPair>& pairs, const InvertOptions& o,
                         const InvertLog& log = {}, const BatchExecutor& executor = {},
                         const ResponseTable* table = nullptr);

// The posteriors of `invert --posterior`, one per row in rows order: the table rows share their
// forward runs (run_pair_posteriors, two free parameters under c's constraint), each three-target
// row has its own around its fit (run_posterior with its three targets, nothing fixed). Every
// forward run goes through executor. Empty when rows is.
std::vector<CalibrationPosterior> row_posteriors(const CalibrationConfig& c,
                                                 const DemForward& forward,
                                                 const std::vector<InvertRow>& rows,
                                                 const CalibrationLog& log = {},
                                                 const BatchExecutor& executor = {});

// Whether any pair gives a confined strength.
bool any_confined(const std::vector<MeasuredPair>& pairs);

}  // namespace cal
