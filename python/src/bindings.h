// The parts of icedem._core, one registration function per file (module.cpp calls them).
#pragma once

#include <pybind11/pybind11.h>

namespace pyice {

namespace py = pybind11;

void bind_run(py::module_& m);        // run.cpp: one forward run and its result
void bind_calibrate(py::module_& m);  // calibrate.cpp: calibrate, invert, validate
void bind_datasets(py::module_& m);   // datasets.cpp: ice relations, Bohai statistics, pairs
void bind_study(py::module_& m);      // study.cpp: sweeps and the built-in case studies

}  // namespace pyice
