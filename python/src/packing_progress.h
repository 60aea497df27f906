// A random packing's trials (dem/packing_progress.h) as the module's progress callbacks get them:
// a dict per trial, rate-limited as the CLI's stderr lines are (calibrate/dem/packing_lines.h:
// the first and the last trial, and at most one a 10 s interval between), with the CLI's line.
#pragma once

#include <pybind11/pybind11.h>

#include <functional>
#include <string>

#include "calibrate/dem/packing_lines.h"
#include "interrupt.h"

namespace pyice {

namespace py = pybind11;

inline const char* trial_state_name(dem::TrialState s) {
  switch (s) {
    case dem::TrialState::Quenching:
      return "quenching";
    case dem::TrialState::Relaxed:
      return "relaxed";
    case dem::TrialState::Jammed:
      return "jammed";
  }
  return "";
}

// {"packing_trial", "draw_fraction", "fire_iterations", "state", "densest_relaxed", "last",
// "trial_s", "line"}, then what `context` adds (the seed, the scene, the run).
inline py::dict packing_dict(const dem::PackingTrial& t, const std::string& line) {
  py::dict d;
  d["packing_trial"] = t.trial;
  d["draw_fraction"] = t.draw_fraction;
  d["fire_iterations"] = t.fire_iterations;
  d["state"] = trial_state_name(t.state);
  d["densest_relaxed"] = t.densest_relaxed;
  d["last"] = t.last;
  d["trial_s"] = t.trial_s;
  d["line"] = line;
  return d;
}

// The hook that calls progress(packing_dict) through guard (the GIL taken; an exception stops
// the work), labelled as the CLI labels the line. progress None: no hook.
inline dem::PackingHook packing_progress(CallbackGuard& guard, const py::object& progress,
                                         const std::string& label,
                                         std::function<void(py::dict&)> context = {}) {
  if (progress.is_none()) return {};
  return cal::rate_limited([&guard, &progress, label, context](const dem::PackingTrial& t) {
    guard.call([&] {
      py::dict d = packing_dict(t, cal::packing_line(label, t));
      if (context) context(d);
      progress(d);
    });
  });
}

}  // namespace pyice
