// A random packing's trials (dem/packing_progress.h) as people read them, at a pace people can
// follow: one line per trial that ends, "<label>: packing trial 2: draw 0.6125, relaxed in 1,386
// FIRE iterations", rate-limited so that the bisection of a large box (minutes, a trial tens of
// seconds) prints a line at least every interval and a small one (a second) only its first and
// last trial. `icedem run`, the calibration's forward model, the studies, the sweeps and the
// Python module's progress callbacks all print through these, so they say the same.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "dem/packing_progress.h"

namespace cal {

// At most one line per interval, except the first and last trial and a trial that took longer.
inline constexpr double kPackingLineInterval_s = 10;

// "<label>: packing trial 3: draw 0.6125, relaxed in 1,386 FIRE iterations"; the last trial adds
// "; packed at draw 0.6125", a quench still going on says "quenching, 870 FIRE iterations so far".
std::string packing_line(const std::string& label, const dem::PackingTrial& t);

// A hook that passes to `sink` the first and the last trial, every trial that took interval_s or
// more, any other once interval_s has passed since the last one passed, and a quench still going
// on once interval_s has passed since the last one passed. A fresh limiter per call: one packing.
dem::PackingHook rate_limited(dem::PackingHook sink, double interval_s = kPackingLineInterval_s);

// rate_limited packing_line(label, trial)s to `say`.
using LineSink = std::function<void(const std::string& line)>;
dem::PackingHook packing_lines(const std::string& label, LineSink say,
                               double interval_s = kPackingLineInterval_s);

}  // namespace cal
