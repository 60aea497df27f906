// What the random packing's bisection tells a caller while it runs (dem/random_packing.h): each
// trial's draw fraction and FIRE iterations as its quench goes and how it ended. The packing of
// a large box (h / D = 20: some 37,000 spheres) takes minutes, a trial tens of seconds; a caller
// shows these so that a user is never left a minute without a line. Observing only: a packing is
// the same with a hook or without.
#pragma once

#include <functional>

#include "dem/types.h"

namespace dem {

enum class TrialState {
  Quenching,  // the quench is still running (a report every 10 FIRE iterations)
  Relaxed,    // its overlaps vanished: the draw is below the box's jamming point
  Jammed,     // its overlaps stayed: at or above the jamming point
};

struct PackingTrial {
  int trial = 0;            // 1, 2, ... in the order the draws are tried
  Real draw_fraction = 0;   // this trial's draw [-]
  int fire_iterations = 0;  // of this trial's quench, so far
  TrialState state = TrialState::Quenching;
  Real densest_relaxed = 0;  // the densest draw that relaxed so far (0: none yet) [-]
  bool last = false;   // the final trial; at its end densest_relaxed is the packing's draw fraction
  double trial_s = 0;  // wall time of this trial so far [s]
};

using PackingHook = std::function<void(const PackingTrial&)>;

}  // namespace dem
