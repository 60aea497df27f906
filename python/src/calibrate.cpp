// icedem._core.calibrate, invert and validate: the calibration file read by
// cal::parse_calibration (with the Python call's settings on top, as the CLI's options go on
// top of its file), solved by cal::run_calibration, cal::invert and cal::run_validation; the
// forward runs through the DEM (cal::DemForward) or a Python callable (forward.h).
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>

#include "bindings.h"
#include "calibrate/dem/validate.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/calibration_problem.h"
#include "calibrate/workflow/calibration_result.h"
#include "calibrate/workflow/invert.h"
#include "calibrate/workflow/invert_confined.h"
#include "calibrate/workflow/journal.h"
#include "calibrate/workflow/response_table_file.h"
#include "config_source.h"
#include "datasets/errors.h"
#include "forward.h"
#include "interrupt.h"
#include "io/errors.h"

namespace pyice {

namespace {

// The calibration file (path, text, dict or None for the defaults) with settings, a dict of
// dotted keys ("method.name": "bobyqa"), on top, validated. Bad input: Failure(kBadInput) with
// the CLI's message, which prefix ("invert: ", "validate: "; calibrate has none) begins.
cal::CalibrationConfig read_calibration(const py::handle& config, const py::dict& settings,
                                        const std::string& prefix) {
  try {
    Source s = read_source(config);
    std::vector<std::string> extra_set;  // "scenes.set+": appended to the file's, as --set
    for (const auto& [k, v] : settings) {
      const std::string key = py::str(k);
      if (key == "scenes.set+")
        extra_set = override_strings(v);
      else
        set_dotted(s.table, key, v);
    }
    cal::CalibrationConfig c = cal::parse_calibration(s.table, s.from_file ? s.file : "");
    c.set.insert(c.set.end(), extra_set.begin(), extra_set.end());
    // Messages name where the input came from; relative scene paths stay relative to the file
    // (or, for text and dicts, to the working directory).
    const std::string file = c.file;
    c.file = s.file.empty() ? "calibration" : s.file;
    c.validate();
    c.file = file;
    return c;
  } catch (const io::ConfigError& e) {
    throw Failure(kBadInput, prefix + e.what());
  } catch (const datasets::DatasetError& e) {
    throw Failure(kBadInput, prefix + e.what());
  }
}

// A calibration and its forward model, built while loading when constraint "auto" needs the
// scenes' packings (each scene file is parsed once).
struct Loaded {
  cal::CalibrationConfig c;
  std::optional<cal::DemForward> forward;
};

Loaded load_calibration(const py::handle& config, const py::dict& settings,
                        const std::string& prefix) {
  Loaded out{read_calibration(config, settings, prefix), std::nullopt};
  try {
    if (out.c.fix == cal::Fix::Auto) {
      out.forward.emplace(cal::make_forward(out.c));
      cal::resolve_constraint(out.c, *out.forward);
    }
    return out;
  } catch (const io::ConfigError& e) {
    throw Failure(kBadInput, prefix + e.what());
  }
}

cal::DemForward dem_forward(const Loaded& l, const std::string& prefix) {
  if (l.forward) return *l.forward;
  try {
    return cal::make_forward(l.c);
  } catch (const io::ConfigError& e) {
    throw Failure(kBadInput, prefix + e.what());
  }
}

py::dict targets_dict(const cal::CalibrationConfig& c, const cal::Targets& t) {
  py::dict d;
  if (!c.dataset.empty()) d["dataset"] = c.dataset;
  if (t.sigma_c_MPa) d["sigma_c_MPa"] = *t.sigma_c_MPa;
  if (t.sigma_f_MPa) d["sigma_f_MPa"] = *t.sigma_f_MPa;
  if (t.ratio) d["ratio"] = *t.ratio;
  return d;
}

// Every point visited, as columns.
py::dict history(const std::vector<cal::Evaluation>& h) {
  std::vector<long long> index;
  std::vector<double> sn, ss, mu, sc, sf, cost, wall;
  std::vector<bool> ok;
  py::list messages;
  for (const cal::Evaluation& e : h) {
    index.push_back(e.index);
    sn.push_back(e.point.sigma_n_MPa), ss.push_back(e.point.sigma_s_MPa),
        mu.push_back(e.point.mu_b);
    sc.push_back(e.strengths.sigma_c_MPa), sf.push_back(e.strengths.sigma_f_MPa);
    cost.push_back(e.cost), wall.push_back(e.wall_s), ok.push_back(e.ok);
    messages.append(e.strengths.message);
  }
  auto arr = [](const auto& v) { return py::array(py::cast(v)); };
  py::dict d;
  d["index"] = arr(index);
  d["sigma_n_MPa"] = arr(sn);
  d["sigma_s_MPa"] = arr(ss);
  d["mu_b"] = arr(mu);
  d["sigma_c_MPa"] = arr(sc);
  d["sigma_f_MPa"] = arr(sf);
  d["cost"] = arr(cost);
  d["ok"] = arr(ok);
  d["wall_s"] = arr(wall);
  d["message"] = messages;
  return d;
}

py::dict scene_run(const cal::SceneRun& r) {
  py::dict d;
  d["status"] = std::string(dem::to_string(r.status));
  d["message"] = r.message;
  d["warning"] = r.warning;
  d["peak_stress_MPa"] = r.peak_stress_MPa;
  d["broken_tension"] = r.broken_tension;
  d["broken_shear"] = r.broken_shear;
  d["wall_s"] = r.wall_s;
  return d;
}

py::dict validation(const cal::ValidationReport& rep) {
  py::list rows, groups;
  for (const cal::ValidationRow& r : rep.rows) {
    py::dict d;
    d["label"] = r.c.label;
    d["group"] = cal::to_string(r.c.group);
    d["overrides"] = r.c.overrides;
    d["compression"] = scene_run(r.compression);
    d["bending"] = scene_run(r.bending);
    d["err_sigma_c"] = r.err_c;
    d["err_sigma_f"] = r.err_f;
    d["err_ratio"] = r.err_ratio;
    if (r.confined) {  // a three-target fit: the confined prism ran too
      d["confined"] = scene_run(*r.confined);
      d["err_sigma_confined"] = r.err_confined;
    }
    d["ok"] = r.ok;
    rows.append(d);
  }
  for (const cal::GroupSummary& g : rep.groups) {
    py::dict d;
    d["group"] = g.group;
    d["n"] = g.n;
    d["mean_err_sigma_c"] = g.mean_c, d["mean_err_sigma_f"] = g.mean_f;
    d["mean_err_ratio"] = g.mean_ratio;
    d["sd_err_sigma_c"] = g.sd_c, d["sd_err_sigma_f"] = g.sd_f;
    d["max_abs_err_sigma_c"] = g.max_abs_c, d["max_abs_err_sigma_f"] = g.max_abs_f;
    if (std::isfinite(g.mean_confined)) {
      d["mean_err_sigma_confined"] = g.mean_confined, d["sd_err_sigma_confined"] = g.sd_confined;
      d["max_abs_err_sigma_confined"] = g.max_abs_confined;
    }
    groups.append(d);
  }
  py::dict d;
  d["parameters"] = point_dict(rep.point);
  d["rows"] = rows;
  d["groups"] = groups;
  d["failed"] = rep.failed;
  d["wall_s"] = rep.wall_s;
  return d;
}

// Runs work() interruptibly, then raises what the Python forward raised, if it did.
template <class F>
auto run_stoppable(F&& work, StopState& state) {
  auto result = run_interruptible(
      [&]() -> std::optional<decltype(work())> {
        try {
          return work();
        } catch (const Stopped&) {
          return std::nullopt;
        }
      },
      state.stop);
  state.rethrow();
  if (!result) throw std::runtime_error("stopped");  // (not reached: only a raise stops)
  return std::move(*result);
}

// The result as `icedem calibrate --json` prints it (the same cal::result_json), plus what only
// Python gets: every point visited as columns, the calibration file of the fit and the text report.
// A user's forward has no DEM scenes: no scene files (its run_overrides are empty already).
py::dict result_dict(const cal::CalibrationResult& r, bool custom_forward) {
  py::dict d = py::module_::import("json").attr("loads")(cal::result_json(r).str());
  if (d.contains("sensitivity")) {
    // The matrices as NumPy arrays (JSON's null, a value not measured, as NaN).
    py::dict s = d["sensitivity"];
    const py::object array = py::module_::import("numpy").attr("array");
    for (const char* key : {"jacobian_unit", "jacobian_physical", "singular_values"})
      if (s.contains(key)) s[key] = array(s[key], py::arg("dtype") = "float64");
  }
  d["history"] = history(r.outcome.history);
  d["result_toml"] = r.outcome.fit.parameters.empty() ? std::string() : cal::result_toml(r);
  d["report"] = cal::result_report(r);
  if (custom_forward)
    for (const cal::CalibrationField& f : cal::result_fields())
      if (f.dem_only) d.attr("pop")(std::string(f.key), py::none());
  return d;
}

// The journal of `out` ("" = none), as the CLI's --out opens it; its errors as the CLI's.
std::unique_ptr<cal::JournalFile> journal_of(const cal::Problem& p, const std::string& out,
                                             bool restart, const py::object& forward) {
  if (out.empty()) return nullptr;
  // A user's forward is another problem than the DEM's on the same bases.
  const std::string tag = forward.is_none() ? "" : "python " + std::string(py::repr(forward));
  return io::opened_output("calibrate: --out", [&] {
    return cal::open_journal(p, {out, false, restart, tag});
  });
}

// cal::load_problem, cal::open_journal and cal::solve: the CLI's calls, with the forward runs on
// this process's threads (the DEM, or a Python callable) and Ctrl-C stopping them.
py::dict calibrate(const py::object& config, const py::dict& settings, const py::object& forward,
                   bool batch, const std::string& out, bool restart, bool validate, bool posterior,
                   const std::string& table, const py::object& log) {
  cal::CalibrationLog line;
  if (!log.is_none())
    line = [&log](const std::string& s) {
      py::gil_scoped_acquire gil;
      log(s);
    };
  // An io::ConfigError is bad input with its message as it is (module.cpp), as the CLI's.
  cal::Problem p = cal::load_problem(read_calibration(config, settings, ""), line,
                                     cal::scene_packing_lines(line));
  // `--table`: the scaling method (and the others' start) at the table's answer.
  if (!table.empty()) cal::start_from_table(p, cal::read_response_table(table), table);
  const bool custom = !forward.is_none();
  StopState state;
  const cal::Forward own = custom ? python_forward(forward, state) : cal::Forward();
  const cal::BatchExecutor executor =
      custom && batch ? python_batch_executor(forward, state)
                      : stoppable_executor(custom ? own : p.forward->forward(), state);
  const std::unique_ptr<cal::JournalFile> journal = journal_of(p, out, restart, forward);
  const cal::CalibrationResult r = run_stoppable(
      [&] {
        return cal::solve(p, journal.get(), {validate, posterior}, line, executor,
                          custom ? &own : nullptr);
      },
      state);
  py::dict d = result_dict(r, custom);
  if (journal) d["out"] = journal->path();
  return d;
}

// ---- invert ----------------------------------------------------------------------------------

std::vector<cal::MeasuredPair> pairs_of(const py::handle& pairs) {
  if (py::isinstance<py::str>(pairs) ||
      py::isinstance(pairs, py::module_::import("os").attr("PathLike"))) {
    try {
      return cal::read_pairs_csv(py::str(py::module_::import("os").attr("fspath")(pairs)));
    } catch (const io::ConfigError& e) {
      throw Failure(kBadInput, std::string("invert: ") + e.what());
    }
  }
  std::vector<cal::MeasuredPair> out;
  int line = 0;
  for (const auto& x : pairs) {
    cal::MeasuredPair p;
    p.line = ++line;
    if (py::isinstance<py::dict>(x)) {
      const auto d = py::reinterpret_borrow<py::dict>(x);
      p.sigma_c_MPa = d["sigma_c_MPa"].cast<double>();
      p.sigma_f_MPa = d["sigma_f_MPa"].cast<double>();
      p.id = d.contains("id") ? std::string(py::str(d["id"])) : std::to_string(line);
      // As the CSV's optional column: absent, None or NaN (an empty cell) for a plain pair.
      if (d.contains("sigma_confined_MPa") && !d["sigma_confined_MPa"].is_none())
        p.sigma_confined_MPa = d["sigma_confined_MPa"].cast<double>();
    } else {
      const auto t = py::reinterpret_borrow<py::sequence>(x);
      p.sigma_c_MPa = t[0].cast<double>();
      p.sigma_f_MPa = t[1].cast<double>();
      p.id = t.size() > 2 ? std::string(py::str(t[2])) : std::to_string(line);
    }
    if (!(p.sigma_c_MPa > 0) || !(p.sigma_f_MPa > 0))
      throw Failure(kBadInput,
                    "invert: pair " + p.id + ": sigma_c_MPa and sigma_f_MPa must be > 0");
    if (std::isinf(p.sigma_confined_MPa) || p.sigma_confined_MPa <= 0)
      throw Failure(kBadInput, "invert: pair " + p.id + ": sigma_confined_MPa must be > 0");
    out.push_back(p);
  }
  return out;
}

// The options as `icedem invert` maps its flags (apps/cmd_invert.cpp): the tabulated parameter
// and its range from the constraint and the file, then the call's options on top.
cal::InvertOptions invert_options(const cal::CalibrationConfig& c, const py::dict& options) {
  cal::InvertOptions o;
  o.shape = c.fix == cal::Fix::Alpha ? cal::Param::MuB : cal::Param::Alpha;
  o.fixed_value = c.fix_value;
  const cal::ParamEntry& range = o.shape == cal::Param::MuB ? c.mu_b : c.alpha;
  o.lower = range.lower, o.upper = range.upper;
  o.sigma_n_lower = c.sigma_n.lower, o.sigma_n_upper = c.sigma_n.upper;
  if (options.contains("range")) {
    const auto r = options["range"].cast<std::vector<double>>();
    if (r.size() != 2) throw Failure(kBadInput, "invert: range takes two numbers, (lower, upper)");
    o.lower = r[0], o.upper = r[1];
  }
  if (options.contains("table_points")) o.table_points = options["table_points"].cast<int>();
  if (options.contains("reference_sigma_n"))
    o.reference_sigma_n = options["reference_sigma_n"].cast<double>();
  if (options.contains("check")) o.check = options["check"].cast<int>();
  if (options.contains("polish")) o.polish = options["polish"].cast<int>();
  if (options.contains("tolerance")) o.rel_tolerance = options["tolerance"].cast<double>();
  if (options.contains("threads")) o.threads = options["threads"].cast<int>();
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw Failure(kBadInput, "invert: " + std::string(e.what()));
  }
  return o;
}

// The inversion as Python gets it: the table, a row per pair, the counts and the CSV.
py::dict invert_dict(const cal::CalibrationConfig& c, const cal::InvertOptions& o,
                     const cal::InvertReport& rep) {
  py::dict table;
  table["parameter"] = cal::to_string(o.shape);
  table["fixed"] = cal::to_string(c.fix);
  table["fixed_value"] = o.fixed_value;
  table["sigma_n_ref_MPa"] = rep.table.sigma_n_ref;
  table["t"] = py::array(py::cast(rep.table.t));
  table["sigma_c_over_sigma_n"] = py::array(py::cast(rep.table.c_over_sn));
  table["sigma_f_over_sigma_n"] = py::array(py::cast(rep.table.f_over_sn));
  table["ratio"] = py::array(py::cast(rep.table.ratio));
  py::list rows;
  int feasible = 0, within = 0, checked = 0;
  for (const cal::InvertRow& r : rep.rows) {
    feasible += r.feasible, within += r.within_tolerance, checked += r.checked;
    py::dict row;
    row["id"] = r.pair.id;
    row["sigma_c_MPa"] = r.pair.sigma_c_MPa;
    row["sigma_f_MPa"] = r.pair.sigma_f_MPa;
    row["feasible"] = r.feasible;
    row["sigma_n_MPa"] = r.point.sigma_n_MPa;
    row["sigma_s_MPa"] = r.point.sigma_s_MPa;
    row["alpha"] = r.point.alpha();
    row["mu_b"] = r.point.mu_b;
    row["checked"] = r.checked;
    row["within_tolerance"] = r.within_tolerance;
    row["err_sigma_c"] = r.err_c;
    row["err_sigma_f"] = r.err_f;
    row["allowed_sigma_c"] = r.allowed_c;
    row["allowed_sigma_f"] = r.allowed_f;
    row["checks"] = r.checks;
    row["reason"] = r.reason;
    if (r.three_targets) {  // the keys of `icedem invert --json` (cal::invert_json)
      row["three_targets"] = true;
      row["sigma_confined_MPa"] = r.pair.sigma_confined_MPa;
      row["achieved_sigma_confined_MPa"] = r.achieved.sigma_confined_MPa;
      row["err_sigma_confined"] = r.err_confined;
    }
    rows.append(row);
  }
  py::dict d;
  d["pairs"] = static_cast<int>(rep.rows.size());
  d["feasible"] = feasible;
  d["checked"] = checked;
  d["within_tolerance"] = within;
  d["evaluations"] = rep.evaluations;
  d["wall_s"] = rep.wall_s;
  d["table"] = table;
  d["rows"] = rows;
  d["csv"] = cal::fitted_csv(rep);
  return d;
}

// The DEM forward of an inversion: the scenes, and the confined prism when a row has a confined
// strength (scenes.confined, as `icedem invert --confined`).
cal::DemForward invert_forward(const Loaded& loaded, bool confined) {
  const cal::DemForward dem = dem_forward(loaded, "invert: ");
  if (!confined) return dem;
  try {
    return dem.with_confined({cal::confined_path(loaded.c), cal::scene_overrides(loaded.c)});
  } catch (const io::ConfigError& e) {
    throw Failure(kBadInput, std::string("invert: ") + e.what());
  }
}

// cal::invert_rows, as `icedem invert` calls it: rows with a confined strength are three-target
// calibrations of their own (calibrate/workflow/invert_confined.h), the others go the table.
py::dict invert(const py::object& pairs, const py::object& config, const py::dict& settings,
                const py::dict& options, const py::object& forward, bool batch,
                const py::object& log) {
  const Loaded loaded = load_calibration(config, settings, "invert: ");
  const cal::CalibrationConfig& c = loaded.c;
  const std::vector<cal::MeasuredPair> measured = pairs_of(pairs);
  const bool confined = cal::any_confined(measured);
  if (!confined && settings.contains("scenes.confined"))
    throw Failure(kBadInput, "invert: --confined " +
                                 std::string(py::str(settings["scenes.confined"])) +
                                 ": no row has a sigma_confined_MPa to run it for");
  // Constraint none: only when every row fixes the three parameters itself (as the CLI).
  const bool all_confined = std::all_of(measured.begin(), measured.end(),
                                        [](const cal::MeasuredPair& m) { return m.confined(); });
  if (c.fix == cal::Fix::None && !(all_confined && !measured.empty()))
    throw Failure(kBadInput,
                  "invert: a pair (sigma_c, sigma_f) fixes two unknowns: give --constraint "
                  "alpha=V or mu_b=V (or a sigma_confined_MPa for each row)");
  const bool custom = !forward.is_none();
  if (custom && confined)
    throw Failure(kBadInput,
                  "invert: rows with sigma_confined_MPa run the confined prism: they need "
                  "icedem's DEM forward model, not a forward of your own");
  const cal::InvertOptions o = invert_options(c, options);
  cal::InvertLog line;
  if (!log.is_none())
    line = [&log](const std::string& s) {
      py::gil_scoped_acquire gil;
      log(s);
    };
  cal::DemForward dem = invert_forward(loaded, confined);
  dem.set_packing_progress(cal::scene_packing_lines(line));
  StopState state;
  const cal::Forward f = custom ? python_forward(forward, state) : dem.forward();
  const cal::BatchExecutor executor =
      custom && batch ? python_batch_executor(forward, state) : stoppable_executor(f, state);
  const cal::InvertReport rep =
      run_stoppable([&] { return cal::invert_rows(c, dem, measured, o, line, executor); }, state);
  return invert_dict(c, o, rep);
}

// ---- validate --------------------------------------------------------------------------------

py::dict validate(const py::object& fitted, const py::dict& settings, bool fresh_fit) {
  py::object source = fitted;
  // A calibration result file: its /result/result_toml.
  if (py::isinstance<py::str>(fitted) &&
      std::filesystem::path(fitted.cast<std::string>()).extension() == ".h5") {
    std::map<std::string, std::string> texts;
    try {
      texts = cal::read_result_texts(fitted.cast<std::string>());
    } catch (const std::exception& e) {
      throw Failure(kBadInput, std::string("validate: ") + e.what());
    }
    if (!texts.count("result_toml"))
      throw Failure(kBadInput, "validate: " + fitted.cast<std::string>() +
                                   ": /result has no result_toml (not an icedem calibration)");
    source = py::str(texts["result_toml"]);
  }
  const Loaded loaded = load_calibration(source, settings, "validate: ");
  const cal::CalibrationConfig& c = loaded.c;
  if (!c.has_fitted())
    throw Failure(kBadInput,
                  "validate: fitted: no fitted parameters: give [fitted] sigma_n_MPa (> 0), alpha "
                  "(> 0) and mu_b (>= 0), or a result file of icedem calibrate");
  const cal::Targets targets = cal::make_targets(c);
  const cal::DemForward dem = dem_forward(loaded, "validate: ");
  const cal::Point p = c.fitted_point();
  std::vector<cal::ValidationCase> cases;
  if (fresh_fit) cases.push_back({"as fitted (fresh run)", cal::CaseGroup::Fit, {}, {}, {}});
  for (const auto& k : cal::validation_cases(cal::validation_options(c), dem, p))
    cases.push_back(k);
  std::atomic<bool> stop{false};
  const cal::ValidationReport rep =
      run_interruptible([&] { return cal::run_validation(dem, p, targets, cases); }, stop);
  py::dict d = validation(rep);
  d["targets"] = targets_dict(c, targets);
  d["run_overrides"] = dem.run_overrides(p);
  d["compression_config"] = cal::compression_path(c);
  d["bending_config"] = cal::bending_path(c);
  for (const cal::ValidationRow& row : rep.rows)
    if (row.compression.status == dem::Status::Diverged ||
        row.bending.status == dem::Status::Diverged)
      d["diverged"] = "validate: " + row.c.label + ": " +
                      (row.compression.status == dem::Status::Diverged ? row.compression.message
                                                                       : row.bending.message);
  return d;
}

}  // namespace

void bind_calibrate(py::module_& m) {
  m.def("calibrate", &calibrate, py::arg("config"), py::arg("settings"), py::arg("forward"),
        py::arg("batch"), py::arg("out"), py::arg("restart"), py::arg("validate"),
        py::arg("posterior"), py::arg("table"), py::arg("log"),
        "cal::load_problem, cal::open_journal and cal::solve (see icedem.calibrate).");
  m.def("invert", &invert, py::arg("pairs"), py::arg("config"), py::arg("settings"),
        py::arg("options"), py::arg("forward"), py::arg("batch"), py::arg("log"),
        "cal::invert (see icedem.invert).");
  m.def("validate", &validate, py::arg("fitted"), py::arg("settings"), py::arg("fresh_fit"),
        "cal::run_validation (see icedem.validate).");
  m.def(
      "calibration_toml",
      [](const py::object& config, const py::dict& settings) {
        return cal::to_toml(load_calibration(config, settings, "").c);
      },
      py::arg("config"), py::arg("settings"), "The resolved calibration file, every key.");
  m.def("calibration_methods", &cal::calibration_methods);
}

}  // namespace pyice
