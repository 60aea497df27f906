// Long work with the GIL released, stoppable by Ctrl-C. The work runs on a thread of its own
// while the calling thread waits without the GIL and, every 50 ms, takes it to let Python run its
// signal handlers (PyErr_CheckSignals: only the main thread's call can see a signal). On
// KeyboardInterrupt the stop flag is set, the work is waited for (the DEM kernel polls the flag,
// dem::Hooks::cancel; a calibration finishes the runs in flight) and the exception is raised.
#pragma once

#include <pybind11/pybind11.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <future>
#include <mutex>
#include <utility>

namespace pyice {

namespace py = pybind11;

// Exit statuses of the CLI (apps/commands.h), carried by the Python exceptions (icedem/errors.py).
constexpr int kBadInput = 2, kDiverged = 3, kNotReached = 4;

// A failure with the CLI's message and exit status; module.cpp turns it into the Python exception
// of that status.
struct Failure : std::runtime_error {
  Failure(int code, const std::string& message) : std::runtime_error(message), code(code) {}
  int code;
};

// A Python callable that raises stops the work; its exception is raised by the caller after the
// work has returned. Thread-safe: the hooks call it from worker threads.
struct CallbackGuard {
  std::atomic<bool> stop{false};
  std::exception_ptr error;
  std::mutex mutex;

  template <class F>
  void call(F&& f) {
    py::gil_scoped_acquire gil;
    try {
      f();
    } catch (...) {
      std::lock_guard lock(mutex);
      if (!error) error = std::current_exception();
      stop = true;
    }
  }
  void rethrow() const {
    if (error) std::rethrow_exception(error);
  }
};

template <class F>
auto run_interruptible(F&& work, std::atomic<bool>& stop) {
  auto done = std::async(std::launch::async, std::forward<F>(work));
  for (;;) {
    {
      py::gil_scoped_release release;
      if (done.wait_for(std::chrono::milliseconds(50)) == std::future_status::ready) break;
    }
    if (PyErr_CheckSignals() != 0) {
      stop = true;
      {
        py::gil_scoped_release release;
        done.wait();
      }
      throw py::error_already_set();
    }
  }
  return done.get();
}

}  // namespace pyice
