// icedem._core: the compiled part of the icedem Python package (python/icedem/__init__.py is the
// API users call; this module is thin over the library). Failures carry the CLI's message and
// exit status and become the exceptions of icedem/errors.py.
#include <pybind11/pybind11.h>

#include "bindings.h"
#include "interrupt.h"
#include "io/errors.h"

namespace py = pybind11;

PYBIND11_MODULE(_core, m) {
  m.doc() = "The compiled part of icedem (use the icedem package, not this module).";
  m.attr("__version__") = ICEDEM_VERSION;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const pyice::Failure& e) {
      const char* name = e.code == pyice::kBadInput   ? "BadInput"
                         : e.code == pyice::kDiverged ? "Diverged"
                                                      : "NotReached";
      const py::object cls = py::module_::import("icedem.errors").attr(name);
      PyErr_SetString(cls.ptr(), e.what());
    } catch (const std::exception& e) {
      // The library's bad input (the CLI's exit status 2) and its complete failures (1), with
      // their messages as they are (io/errors.h).
      const bool bad = io::is_bad_input(e);
      if (!bad && !dynamic_cast<const io::OutputError*>(&e)) throw;
      const py::object cls = py::module_::import("icedem.errors").attr(bad ? "BadInput" : "Error");
      PyErr_SetString(cls.ptr(), e.what());
    }
  });
  pyice::bind_run(m);
  pyice::bind_calibrate(m);
  pyice::bind_datasets(m);
  pyice::bind_study(m);
}
