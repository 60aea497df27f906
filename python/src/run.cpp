// icedem._core.run: one forward run (dem::simulate) of a configuration read by io::parse_config,
// as `icedem run FILE --set ...` does, and the native result the Python RunResult is made from.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <exception>
#include <mutex>

#include "bindings.h"
#include "config_source.h"
#include "dem/simulate.h"
#include "interrupt.h"
#include "io/config.h"
#include "io/result_fields.h"
#include "io/result_file.h"

namespace pyice {

namespace {

// A finished run with the configuration that made it (for save()).
struct NativeRun {
  dem::Result result;
  std::string config_toml;
};

template <class T>
py::array_t<T> array(const std::vector<T>& v) {
  return py::array_t<T>(static_cast<py::ssize_t>(v.size()), v.data());
}

// The Python fields of io/result_fields.h: the keys and units of `icedem run --json` and the
// result file's energies, at full precision; None where the key does not apply to the scene (the
// CLI's null), NaN where a measurement is undefined.
py::dict scalars(const dem::Result& r) {
  py::dict d;
  for (const io::ResultField& f : io::result_fields()) {
    if (!f.carried_by(io::kPython)) continue;
    const std::optional<io::FieldValue> v = io::key_value(f, r);
    const std::string key(f.key);
    if (!v)
      d[key.c_str()] = py::none();
    else
      std::visit([&](const auto& x) { d[key.c_str()] = py::cast(x); }, *v);
  }
  return d;
}

py::dict curve(const dem::Curve& c) {
  py::dict d;
  d["time_s"] = array(c.time);
  d["displacement_m"] = array(c.displacement);
  d["force_N"] = array(c.force);
  d["stress_Pa"] = array(c.stress);
  d["strain"] = array(c.strain);
  d["sample_strain"] = array(c.sample_strain);
  return d;
}

py::dict breaks(const std::vector<dem::BreakEvent>& b) {
  const auto n = static_cast<py::ssize_t>(b.size());
  py::array_t<long long> step(n);
  py::array_t<double> time(n);
  py::array_t<std::int8_t> mode(n);
  py::array_t<int> bond(n);
  py::array_t<double> position({n, py::ssize_t{3}});
  auto p = position.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    step.mutable_at(i) = b[i].step;
    time.mutable_at(i) = b[i].time;
    mode.mutable_at(i) = static_cast<std::int8_t>(b[i].mode);
    bond.mutable_at(i) = b[i].bond;
    for (int k = 0; k < 3; ++k) p(i, k) = b[i].position[k];
  }
  py::dict d;
  d["step"] = step;
  d["time_s"] = time;
  d["mode"] = mode;  // 0 = tension, 1 = shear
  d["bond"] = bond;
  d["position_m"] = position;
  return d;
}

// The configuration of `icedem run FILE --set ...`: the file (or text, or dict), the overrides in
// order, the section rule of both scenes last. Bad input is Failure(kBadInput) with the message
// of apps/common.cpp load_run_config.
io::RunConfig load_run(const py::handle& config, const py::handle& overrides,
                       const std::string& section) {
  std::string file = "config";
  try {
    Source s = read_source(config);
    if (s.file.empty()) throw io::ConfigError("", "", "run needs a configuration");
    file = s.file;
    std::vector<std::string> sets = override_strings(overrides);
    if (!section.empty())
      for (const std::string& o : io::section_overrides(section)) sets.push_back(o);
    for (const std::string& o : sets) io::apply_override(s.table, o, "--set");
    return io::parse_config(s.table, s.file);
  } catch (const io::ConfigError& e) {
    throw Failure(kBadInput, e.what());
  } catch (const dem::ParameterError& e) {
    throw Failure(kBadInput, file + ": " + e.what());
  }
}

NativeRun run(const py::object& config, const py::object& overrides, const std::string& section,
              const py::object& progress, double progress_interval_s) {
  const io::RunConfig cfg = load_run(config, overrides, section);
  std::atomic<bool> stop{false};
  std::exception_ptr callback_error;
  std::mutex error_mutex;
  dem::Hooks hooks;
  hooks.cancel = &stop;
  hooks.progress_interval_s = progress_interval_s;
  if (!progress.is_none()) {
    hooks.progress = [&](const dem::Progress& p) {
      py::gil_scoped_acquire gil;
      try {
        py::dict d;
        d["step"] = static_cast<long long>(p.step);
        d["time_s"] = p.time;
        d["displacement_mm"] = p.displacement * 1e3;
        d["stress_MPa"] = p.stress / 1e6;
        d["peak_stress_MPa"] = p.peak_stress / 1e6;
        d["broken"] = p.broken;
        progress(d);
      } catch (...) {
        // A callback that raises stops the run; its exception is raised by run().
        std::lock_guard lock(error_mutex);
        callback_error = std::current_exception();
        stop = true;
      }
    };
  }
  NativeRun out;
  out.config_toml = io::to_toml(cfg);
  out.result = run_interruptible(
      [&] {
        try {
          return dem::simulate(cfg.scene, cfg.material, cfg.run, hooks);
        } catch (const dem::ParameterError& e) {
          throw Failure(kBadInput, e.what());
        }
      },
      stop);
  if (callback_error) std::rethrow_exception(callback_error);
  return out;
}

}  // namespace

void bind_run(py::module_& m) {
  py::class_<NativeRun>(m, "NativeRun", "A finished forward run (icedem.RunResult holds one).")
      .def(
          "scalars", [](const NativeRun& r) { return scalars(r.result); },
          "The keys of `icedem run --json`, at full precision.")
      .def(
          "curve", [](const NativeRun& r) { return curve(r.result.curve); },
          "The load curve as NumPy arrays (SI units, as in the result file's /curve).")
      .def(
          "breaks", [](const NativeRun& r) { return breaks(r.result.breaks); },
          "The bond breaks as NumPy arrays (as in the result file's /breaks).")
      .def_property_readonly("config_toml", [](const NativeRun& r) { return r.config_toml; })
      .def(
          "save",
          [](const NativeRun& r, const std::string& path) {
            py::gil_scoped_release release;
            io::write_result_file(path, r.result, r.config_toml);
          },
          py::arg("path"), "Writes the result file of `icedem run --out PATH` (HDF5 and .xmf).");
  m.def("run", &run, py::arg("config"), py::arg("overrides") = py::none(), py::arg("section") = "",
        py::arg("progress") = py::none(), py::arg("progress_interval_s") = 1.0,
        "One forward run; raises icedem.BadInput for bad input (see icedem.run).");
  m.def(
      "resolved_config",
      [](const py::object& config, const py::object& overrides, const std::string& section) {
        return io::to_toml(load_run(config, overrides, section));
      },
      py::arg("config"), py::arg("overrides") = py::none(), py::arg("section") = "",
      "The configuration with every key, as TOML text (raises icedem.BadInput).");
}

}  // namespace pyice
