// Where the forward runs of a calibration or an inversion go from Python: the library's DEM
// forward (cal::DemForward) or a Python callable, on threads of this process, through a
// cal::BatchExecutor that stops starting points once asked to (Ctrl-C, or the callable raised).
#pragma once

#include <pybind11/pybind11.h>

#include <atomic>
#include <exception>
#include <mutex>
#include <stdexcept>

#include "calibrate/problem/objective.h"

namespace pyice {

namespace py = pybind11;

// Thrown by the executor once stopped: ends the calibration (the journal keeps what ran).
struct Stopped : std::runtime_error {
  Stopped() : std::runtime_error("stopped") {}
};

struct StopState {
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::exception_ptr error;  // the first exception a Python forward raised
  void fail(std::exception_ptr e);
  void rethrow();  // the Python forward's exception, if any (GIL held)
};

// A Python callable as a cal::Forward. Called with the parameters as a dict (sigma_n_MPa,
// sigma_s_MPa, alpha, mu_b), it returns (sigma_c_MPa, sigma_f_MPa), a dict with those keys, or
// None for a rejected point (so does a NaN). The GIL is taken inside: batch points run from
// several threads at once, side by side where the callable releases the GIL itself.
cal::Forward python_forward(py::object callable, StopState& state);

// A callable that takes the whole batch (a list of those dicts) and returns a list of results.
cal::BatchExecutor python_batch_executor(py::object callable, StopState& state);

// Up to `threads` points at once through forward (the library's thread executor, plus the stop).
cal::BatchExecutor stoppable_executor(cal::Forward forward, StopState& state);

// The parameters of a point as the dict a Python forward gets.
py::dict point_dict(const cal::Point& p);

}  // namespace pyice
