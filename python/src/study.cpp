// icedem._core.sweep, study and resolution: `icedem sweep` and `icedem study NAME` through the
// same library calls (study::load_sweep and study::run_sweep_table; study::find_case_study,
// select_cases, run_cases and case_report; study::run_resolution), returning what their --json
// prints.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <thread>
#include <type_traits>

#include "bindings.h"
#include "config_source.h"
#include "interrupt.h"
#include "io/config.h"
#include "packing_progress.h"
#include "study/case_report.h"
#include "study/case_study.h"
#include "study/resolution.h"
#include "study/sweep.h"
#include "study/sweep_runner.h"

namespace pyice {

namespace {

py::object json_value(const io::Json& j) {
  return py::module_::import("json").attr("loads")(j.str());
}

py::dict sweep_progress(const study::SweepProgress& p) {
  py::dict d;
  d["total"] = p.total;
  d["done"] = p.done;
  d["resumed"] = p.resumed;
  d["failed"] = p.failed;
  d["running"] = p.running;
  d["elapsed_s"] = p.elapsed_s;
  d["eta_s"] = p.eta_s;
  d["status"] = p.last ? py::cast(p.last_status) : py::none();
  return d;
}

py::object sweep(const std::string& file, const std::string& out, bool restart, int threads,
                 const std::string& section, const py::object& progress) {
  const study::Sweep s = study::load_sweep(file, section);
  if (out.empty()) throw Failure(kBadInput, "sweep: --out FILE.h5 is required");
  CallbackGuard guard;
  study::SweepOptions o;
  o.jobs = threads;
  o.restart = restart;
  o.cancel = &guard.stop;
  if (!progress.is_none())
    o.progress = [&](const study::SweepProgress& p) {
      guard.call([&] { progress(sweep_progress(p)); });
    };
  o.packing = [&](const study::RunPoint& r) {
    const std::uint64_t seed = r.config.material.seed;
    return packing_progress(guard, progress,
                            "sweep: run " + std::to_string(r.index) + " " + s.scenes[r.scene] +
                                " seed " + std::to_string(seed),
                            [&r, &s, seed](py::dict& d) {
                              d["run"] = r.index;
                              d["scene"] = s.scenes[r.scene];
                              d["seed"] = seed;
                            });
  };
  const study::SweepSummary sum =
      run_interruptible([&] { return study::run_sweep_table(s, out, o); }, guard.stop);
  guard.rethrow();
  return json_value(study::sweep_summary_json(s, sum, out));
}

py::object case_study(const std::string& name, int replicates, const std::string& group,
                      const std::vector<std::string>& labels, const py::object& set,
                      const std::string& section, int threads, const py::object& progress) {
  if (name == "resolution")
    throw Failure(
        kBadInput,
        "study resolution: runs calibrations, not cases; from Python call "
        "icedem.calibrate(spheres_across=...) per size, or run `icedem study resolution`");
  const study::CaseStudy chosen = study::find_case_study(name);
  // As the CLI: the study's own replicate count unless given, --section after every --set.
  const int reps = replicates > 0 ? replicates : chosen.replicates;
  std::vector<std::string> common = override_strings(set);
  if (!section.empty())
    for (const std::string& o : io::section_overrides(section)) common.push_back(o);
  const std::vector<study::StudyCase> cases = study::select_cases(chosen, group, labels, common);
  const int workers =
      std::max(1, threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency()));
  CallbackGuard guard;
  study::CaseProgress done;
  if (!progress.is_none())
    done = [&](size_t d, size_t total, const study::StudyCase& sc, const dem::Result& r) {
      guard.call([&] {
        py::dict p;
        p["done"] = d;
        p["total"] = total;
        p["group"] = sc.group;
        p["label"] = sc.label;
        p["peak_stress_MPa"] = r.peak_stress / 1e6;
        p["status"] = dem::to_string(r.status);
        progress(p);
      });
    };
  const study::CasePacking packing = [&](const study::StudyCase& sc, std::uint64_t seed) {
    return packing_progress(
        guard, progress,
        "study " + name + ": " + sc.group + " / " + sc.label + " seed " + std::to_string(seed),
        [&sc, seed](py::dict& d) {
          d["group"] = sc.group;
          d["label"] = sc.label;
          d["seed"] = seed;
        });
  };
  const study::CaseRuns runs = run_interruptible(
      [&] { return study::run_cases(cases, reps, common, workers, done, &guard.stop, packing); },
      guard.stop);
  guard.rethrow();
  py::object d =
      json_value(study::case_report_json(study::case_report(chosen, cases, runs.results, reps)));
  d["sections_csv"] = runs.sections_csv;
  return d;
}

// `icedem study resolution` (study::run_resolution); options are the CLI's flags by their Python
// names (spheres_across, calibration, target, sigma_c, sigma_f, compression, bending, set,
// max_evaluations, realizations, journals, cold_starts).
py::object resolution(const py::dict& options, const py::object& log) {
  study::ResolutionOptions o;
  const auto get = [&](const char* key, auto& field) {
    if (options.contains(key) && !options[key].is_none())
      field = options[key].cast<std::decay_t<decltype(field)>>();
  };
  get("spheres_across", o.spheres_across);
  get("calibration", o.calibration);
  get("target", o.target);
  get("sigma_c", o.sigma_c);
  get("sigma_f", o.sigma_f);
  get("compression", o.compression);
  get("bending", o.bending);
  get("max_evaluations", o.max_evaluations);
  get("realizations", o.realizations);
  get("journals", o.journals);
  get("cold_starts", o.cold_starts);
  if (options.contains("set")) o.set = override_strings(options["set"]);
  if (options.contains("section") && !options["section"].is_none())
    for (const std::string& s : io::section_overrides(options["section"].cast<std::string>()))
      o.set.push_back(s);
  if (!log.is_none()) {
    o.log = [&log](const std::string& line) {
      py::gil_scoped_acquire gil;
      log(line);
    };
    o.packing = cal::scene_packing_lines(o.log);
    o.on_size = [&log](const std::string& label) {
      py::gil_scoped_acquire gil;
      log("calibrating at " + label);
    };
  }
  study::ResolutionReport r;
  {
    py::gil_scoped_release release;
    r = study::run_resolution(o);
  }
  py::object d = json_value(study::resolution_json(r));
  d["csv"] = study::resolution_csv(r);
  return d;
}

}  // namespace

void bind_study(py::module_& m) {
  m.def("sweep", &sweep, py::arg("file"), py::arg("out"), py::arg("restart") = false,
        py::arg("threads") = 0, py::arg("section") = "", py::arg("progress") = py::none(),
        "A sweep file's runs into its resumable HDF5 table, as `icedem sweep` (see icedem.sweep).");
  m.def("study", &case_study, py::arg("name"), py::arg("replicates") = 0, py::arg("group") = "",
        py::arg("cases") = std::vector<std::string>{}, py::arg("set") = py::none(),
        py::arg("section") = "", py::arg("threads") = 0, py::arg("progress") = py::none(),
        "A built-in case study, as `icedem study NAME` (see icedem.study).");
  m.def("resolution", &resolution, py::arg("options"), py::arg("log") = py::none(),
        "The resolution study, as `icedem study resolution --json` (see icedem.study).");
  m.def("study_names", &study::case_study_names, "The built-in case studies.");
}

}  // namespace pyice
