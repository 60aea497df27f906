// `icedem calibrate --posterior`: the posterior of a calibration problem
// (calibrate/solvers/posterior.h) around its point fit, its forward runs in the calibration's
// journal, and its JSON and HDF5 output. The CLI calls run_posterior after run_calibration and adds
// what it returns to its result.
#pragma once

#include <string>

#include "calibrate/solvers/posterior.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/invert.h"
#include "calibrate/workflow/journal.h"
#include "io/json.h"

namespace cal {

// The model's own scatter of an evaluation: the standard error of the forward's mean over
// packing realizations, relative, when the forward runs realizations; zero until it does.
ModelScatter realization_scatter(const Evaluation& e);

// The options of c ([posterior], [targets] scatter, [method] seed and threads) around the point
// fit `centre` (unit coordinates; empty: the whole box, e.g. a problem with no point fit).
PosteriorOptions posterior_options(const CalibrationConfig& c,
                                   const std::vector<double>& centre = {});

struct CalibrationPosterior {
  PosteriorOptions options;
  PosteriorResult result;
  std::vector<std::string> free;  // free parameter names, the samples' columns
  Targets targets;
  std::optional<Point> point_fit;  // the calibration's fit, when it has one
  double wall_s = 0;
};

// Runs the posterior of c around the outcome's fit (the whole box without one, e.g. constraint
// none), appending its forward runs to the journal (phases posterior-design, posterior,
// predictive) and reusing every journalled run.
CalibrationPosterior run_posterior(const CalibrationConfig& c, const DemForward& forward,
                                   const CalibrationOutcome& outcome, JournalFile* journal,
                                   const CalibrationLog& log = {},
                                   const BatchExecutor& executor = {});

// A posterior per inverted pair (`invert --posterior`), around each feasible row's point, all
// sharing their forward runs (cal::sample_posteriors); c gives the space (its constraint and
// bounds), the scatter and the [posterior] settings. No journal: invert keeps none.
std::vector<CalibrationPosterior> run_pair_posteriors(const CalibrationConfig& c,
                                                      const DemForward& forward,
                                                      const std::vector<InvertRow>& rows,
                                                      const CalibrationLog& log = {},
                                                      const BatchExecutor& executor = {});

// The JSON object `posterior` (docs/calibration.md 8).
io::Json posterior_json(const CalibrationPosterior& p);
// Samples, weights and the predictive runs as /result arrays (posterior_*; predictive_*).
void add_posterior_arrays(const CalibrationPosterior& p, ResultRecord& rec);

}  // namespace cal
