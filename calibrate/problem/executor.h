// Where the forward runs of a batch of points go. A calibration's optimiser, its difference
// stencils and the batch inversion hand whole batches to a BatchExecutor and never care who runs
// them: by default threads of this process (thread_executor), under an MPI launcher the ranks
// (calibrate/dem/forward_mpi.h). Every forward run is a pure function of its point, so the
// strengths are the same bit for bit wherever they ran; only the wall times differ. The types
// (BatchExecutor, PointDone) are in calibrate/problem/objective.h, which the Objective needs.
#pragma once

#include <vector>

#include "calibrate/problem/objective.h"
#include "calibrate/problem/parameters.h"

namespace cal {

// The default: up to `threads` points at once on std::threads of this process (the calling
// thread is one of them), each point through `forward`.
BatchExecutor thread_executor(Forward forward);

// A batch through any executor, the strengths in input order (for callers without a journal).
std::vector<Strengths> run_points(const BatchExecutor& executor, const std::vector<Point>& points,
                                  bool need_c, bool need_f, int threads);

}  // namespace cal
