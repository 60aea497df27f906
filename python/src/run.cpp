// icedem._core.run: one forward run (dem::simulate) of a configuration read by io::parse_config,
// as `icedem run FILE --set ...` does, and the native result the Python RunResult is made from.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <exception>
#include <limits>
#include <mutex>

#include "bindings.h"
#include "config_source.h"
#include "dem/simulate.h"
#include "interrupt.h"
#include "io/config.h"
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

// The keys and units of `icedem run --json` (README "run --json"), at full precision; None where
// the key does not apply to the scene (the CLI's null), NaN where a measurement is undefined.
py::dict scalars(const dem::Result& r) {
  const bool bending = r.scene == "bending";
  const py::object none = py::none();
  auto bending_only = [&](double v) -> py::object { return bending ? py::float_(v) : none; };
  auto compression_only = [&](long long v) -> py::object { return bending ? none : py::int_(v); };
  auto compression_value = [&](double v) -> py::object { return bending ? none : py::float_(v); };
  py::dict d;
  d["scene"] = r.scene;
  d["status"] = std::string(dem::to_string(r.status));
  d["peak_stress_MPa"] = r.peak_stress / 1e6;
  d["peak_force_N"] = r.peak_force;
  d["strain_at_peak"] = r.strain_at_peak;
  d["deflection_at_peak_mm"] = r.deflection_at_peak * 1e3;
  d["modulus_GPa"] = r.modulus / 1e9;
  d["sample_modulus_GPa"] = compression_value(r.sample_modulus / 1e9);
  d["section"] = r.section;
  d["section_width_mm"] = r.section_width * 1e3;
  d["section_height_mm"] = r.section_height * 1e3;
  d["loading_speed_m_s"] = r.loading_speed;
  d["approach_speed_m_s"] = r.approach_speed;
  d["particles"] = r.particles;
  d["bonds"] = r.bonds;
  d["porosity"] = r.porosity;
  d["coordination"] = r.coordination;
  d["fabric_anisotropy"] = r.fabric_anisotropy;
  py::list by_wall;
  for (double c : r.coordination_by_wall) by_wall.append(c);
  d["coordination_by_wall_distance"] = by_wall;
  d["solid_fraction"] = r.solid_fraction;
  d["interior_solid_fraction"] = r.interior_solid_fraction;
  d["packing_draw_fraction"] = r.packing_draw_fraction;
  d["packing_trials"] = r.packing_trials;
  d["packing_fire_iterations"] = r.packing_fire_iterations;
  d["broken_tension"] = r.broken_tension;
  d["broken_shear"] = r.broken_shear;
  d["broken_shear_softened"] = r.broken_shear_softened;
  d["steps"] = static_cast<long long>(r.steps);
  d["dt_s"] = r.dt;
  d["dt_critical_s"] = r.dt_critical;
  d["wall_s"] = r.wall_s;
  d["failed_step"] = static_cast<long long>(r.failed_step);
  d["message"] = r.message;
  d["contact_lost_step"] = static_cast<long long>(r.contact_lost_step);
  d["warning"] = r.warning;
  d["span_mm"] = bending_only(r.span * 1e3);
  d["span_requested_mm"] = bending_only(r.span_requested * 1e3);
  d["max_horizontal_reaction_fraction"] = r.max_horizontal_reaction_fraction;
  d["max_transverse_reaction_fraction"] = r.max_transverse_reaction_fraction;
  d["breaks_before_peak"] = static_cast<long long>(r.breaks_before_peak);
  d["tension_zone_break_fraction"] = r.tension_zone_break_fraction;
  d["breaks_near_platens"] = compression_only(r.breaks_near_platens);
  d["breaks_near_platens_before_peak"] = compression_only(r.breaks_near_platens_before_peak);
  d["confining_stress_at_peak_MPa"] = r.confining_stress_at_peak / 1e6;
  d["confining_target_at_peak_MPa"] = r.confining_target_at_peak / 1e6;
  d["servo_error"] = r.servo_error;
  // In the result file (io/result_file.cpp), not in the JSON.
  d["work_input_J"] = r.work_input;
  d["kinetic_energy_J"] = r.kinetic_energy;
  d["strain_energy_J"] = r.strain_energy;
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
