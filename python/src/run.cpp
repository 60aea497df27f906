// icedem._core.run: one forward run (dem::simulate) of a configuration read by io::parse_config,
// as `icedem run FILE --set ...` does, and the native result the Python RunResult is made from.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <exception>
#include <mutex>

#include "bindings.h"
#include "calibrate/dem/run_ensemble.h"
#include "config_source.h"
#include "dem/simulate.h"
#include "interrupt.h"
#include "io/config.h"
#include "io/result_fields.h"
#include "io/result_file.h"
#include "packing_progress.h"

namespace pyice {

namespace {

// A finished run with the configuration that made it (for save()). For an ensemble, result is
// the first run's (what `icedem run --out` writes), shown the result whose fields the CLI's JSON
// prints and ensemble_json the keys the ensemble adds (cal::add_ensemble_keys).
struct NativeRun {
  dem::Result result, shown;
  std::string config_toml;
  std::string ensemble_json = "{}";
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
// of apps/common.cpp load_run_config (an io::ConfigError is bad input as it is, module.cpp).
// `file` is set to the name messages give the configuration.
io::RunConfig load_run(const py::handle& config, const py::handle& overrides,
                       const std::string& section, std::string* file = nullptr) {
  Source s = read_source(config);
  if (s.file.empty()) throw io::ConfigError("", "", "run needs a configuration");
  if (file) *file = s.file;
  std::vector<std::string> sets = override_strings(overrides);
  if (!section.empty())
    for (const std::string& o : io::section_overrides(section)) sets.push_back(o);
  for (const std::string& o : sets) io::apply_override(s.table, o, "--set");
  try {
    return io::parse_config(s.table, s.file);
  } catch (const dem::ParameterError& e) {
    throw Failure(kBadInput, s.file + ": " + e.what());
  }
}

// `icedem run --repeat N` / `--realizations N` (cal::run_seeds): progress is called once per
// finished run with done, n, seed, peak_stress_MPa and status.
NativeRun run_ensemble(const io::RunConfig& cfg, const cal::RunEnsembleOptions& e,
                       const py::object& progress) {
  CallbackGuard guard;
  cal::SeedDone done;
  if (!progress.is_none())
    done = [&](int d, int n, std::uint64_t seed, const dem::Result& r) {
      guard.call([&] {
        py::dict p;
        p["done"] = d;
        p["n"] = n;
        p["seed"] = seed;
        p["peak_stress_MPa"] = r.peak_stress / 1e6;
        p["status"] = dem::to_string(r.status);
        progress(p);
      });
    };
  const cal::SeedPackingHook packing = [&](std::uint64_t seed) {
    return packing_progress(guard, progress, "run: seed " + std::to_string(seed),
                            [seed](py::dict& d) { d["seed"] = seed; });
  };
  const std::vector<dem::Result> runs = run_interruptible(
      [&] { return cal::run_seeds(cfg, e.runs(), e.jobs, done, &guard.stop, packing); },
      guard.stop);
  guard.rethrow();
  NativeRun out;
  out.config_toml = io::to_toml(cfg);
  if (const dem::Result* x = cal::first_diverged(runs)) {
    out.result = out.shown = *x;  // as the CLI: the diverged run's report, nothing else
    return out;
  }
  out.result = runs.front();
  out.shown = cal::shown_result(runs, e);
  io::Json keys;
  cal::add_ensemble_keys(keys, runs, e);
  out.ensemble_json = keys.str();
  return out;
}

NativeRun run(const py::object& config, const py::object& overrides, const std::string& section,
              const py::object& progress, double progress_interval_s, int repeat, int realizations,
              int threads) {
  std::string file;
  const io::RunConfig cfg = load_run(config, overrides, section, &file);
  const cal::RunEnsembleOptions e{repeat, realizations, threads};
  cal::check_ensemble(e, cfg, file);
  if (e.runs() > 1) return run_ensemble(cfg, e, progress);
  CallbackGuard guard;
  dem::Hooks hooks;
  hooks.cancel = &guard.stop;
  hooks.progress_interval_s = progress_interval_s;
  if (!progress.is_none()) {
    hooks.progress = [&](const dem::Progress& p) {
      guard.call([&] {
        py::dict d;
        d["step"] = static_cast<long long>(p.step);
        d["time_s"] = p.time;
        d["displacement_mm"] = p.displacement * 1e3;
        d["stress_MPa"] = p.stress / 1e6;
        d["peak_stress_MPa"] = p.peak_stress / 1e6;
        d["broken"] = p.broken;
        progress(d);
      });
    };
  }
  hooks.packing = packing_progress(guard, progress, "run " + cfg.scene_name);
  NativeRun out;
  out.config_toml = io::to_toml(cfg);
  out.result = run_interruptible(
      [&] { return dem::simulate(cfg.scene, cfg.material, cfg.run, hooks); }, guard.stop);
  guard.rethrow();
  out.shown = out.result;
  return out;
}

}  // namespace

void bind_run(py::module_& m) {
  py::class_<NativeRun>(m, "NativeRun", "A finished forward run (icedem.RunResult holds one).")
      .def(
          "scalars",
          [](const NativeRun& r) {
            py::dict d = scalars(r.shown);
            d.attr("update")(py::module_::import("json").attr("loads")(r.ensemble_json));
            return d;
          },
          "The keys of `icedem run --json` (with --repeat or --realizations), at full precision.")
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
        py::arg("repeat") = 1, py::arg("realizations") = 1, py::arg("threads") = 0,
        "One forward run, or an ensemble of seeds (cal::run_seeds); raises icedem.BadInput for "
        "bad input (see icedem.run).");
  m.def(
      "resolved_config",
      [](const py::object& config, const py::object& overrides, const std::string& section) {
        return io::to_toml(load_run(config, overrides, section));
      },
      py::arg("config"), py::arg("overrides") = py::none(), py::arg("section") = "",
      "The configuration with every key, as TOML text (raises icedem.BadInput).");
}

}  // namespace pyice
