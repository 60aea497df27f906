#include "calibrate/dem_forward.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <exception>
#include <filesystem>
#include <sstream>

#include "dem/simulate.h"
#include "parallel/thread_pool.h"

namespace cal {

std::string default_examples_dir() {
  // ICEDEM_DATASETS_DIR is <source>/datasets (a public compile definition of icedem_datasets).
  return (std::filesystem::path(ICEDEM_DATASETS_DIR).parent_path() / "examples").string();
}
std::string default_compression_path() {
  return (std::filesystem::path(default_examples_dir()) / "compression.toml").string();
}
std::string default_bending_path() {
  return (std::filesystem::path(default_examples_dir()) / "bending.toml").string();
}

std::string round_trip(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  // A whole number needs ".0" to stay a TOML float (mu_b = 0 reads either way, but be plain).
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::vector<std::string> point_overrides(const Point& p) {
  return {"material.sigma_n_MPa=" + round_trip(p.sigma_n_MPa),
          "material.sigma_s_MPa=" + round_trip(p.sigma_s_MPa),
          "material.mu_b=" + round_trip(p.mu_b)};
}

DemForward::Base DemForward::load(const SceneBase& b, const std::string& scene) {
  Base out{b, io::read_toml_file(b.path)};
  for (const std::string& o : b.overrides) io::apply_override(out.table, o, "--set");
  // Parse once now, so that bad input is rejected before any run.
  const io::RunConfig c = io::parse_config(out.table, b.path);
  if (c.scene_name != scene)
    throw io::ConfigError(b.path, "scene",
                          "is \"" + c.scene_name + "\", but this file is used as the " + scene +
                              " base (set scene = \"" + scene + "\" or pass the other file)");
  return out;
}

DemForward::DemForward(SceneBase compression, SceneBase bending, std::vector<double> replicas)
    : compression_(std::move(compression)),
      bending_(std::move(bending)),
      replicas_(std::move(replicas)) {
  c_ = std::make_shared<const Base>(load(compression_, "compression"));
  b_ = std::make_shared<const Base>(load(bending_, "bending"));
}

io::RunConfig DemForward::config(const std::string& scene, const Point& p,
                                 const std::vector<std::string>& extra) const {
  const Base& base = scene == "compression" ? *c_ : *b_;
  toml::table t = base.table;  // deep copy: the base is shared between threads
  for (const std::string& o : point_overrides(p)) io::apply_override(t, o, "calibration point");
  for (const std::string& o : extra) io::apply_override(t, o, "--set");
  return io::parse_config(t, base.source.path);
}

SceneRun DemForward::run_scene(const std::string& scene, const Point& p,
                               const std::vector<std::string>& extra) const {
  SceneRun s;
  const auto start = std::chrono::steady_clock::now();
  try {
    const io::RunConfig c = config(scene, p, extra);
    const dem::Result r = dem::simulate(c.scene, c.material, c.run);
    s.status = r.status;
    s.message = r.message;
    s.warning = r.warning;
    s.peak_stress_MPa = r.peak_stress / 1e6;
    s.broken_tension = r.broken_tension;
    s.broken_shear = r.broken_shear;
  } catch (const std::exception& e) {
    // Invalid parameters (e.g. a strength the configuration refuses): a rejected point.
    s.status = dem::Status::Refused;
    s.message = e.what();
  }
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

std::vector<SceneTask> DemForward::tasks(const Point& p, bool need_c, bool need_f) const {
  std::vector<SceneTask> out;
  for (const bool compression : {true, false}) {
    if (!(compression ? need_c : need_f)) continue;
    if (replicas_.empty()) out.push_back({p, compression, -1});
    for (std::size_t r = 0; r < replicas_.size(); ++r)
      out.push_back({p, compression, static_cast<int>(r)});
  }
  return out;
}

SceneRun DemForward::run_task(const SceneTask& t) const {
  const char* scene = t.compression ? "compression" : "bending";
  if (t.replica < 0) return run_scene(scene, t.point);
  if (t.replica >= static_cast<int>(replicas_.size())) {
    SceneRun bad;
    bad.message =
        "replica " + std::to_string(t.replica) + " of " + std::to_string(replicas_.size());
    return bad;
  }
  return run_scene(
      scene, t.point,
      {"run.dt_fraction=" + round_trip(replicas_[static_cast<std::size_t>(t.replica)])});
}

SceneRun DemForward::reduce(const std::vector<SceneRun>& runs) const {
  if (replicas_.empty()) return runs.empty() ? SceneRun{} : runs.front();
  SceneRun mean;
  mean.status = dem::Status::Ok;
  mean.peak_stress_MPa = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const SceneRun& r = runs[i];
    mean.wall_s += r.wall_s;
    if (r.status != dem::Status::Ok || !r.warning.empty()) {
      SceneRun failed = r;
      failed.message =
          "at run.dt_fraction=" + round_trip(replicas_[i]) + ": " + r.message + r.warning;
      return failed;
    }
    mean.peak_stress_MPa += r.peak_stress_MPa / replicas_.size();
    mean.broken_tension += r.broken_tension;
    mean.broken_shear += r.broken_shear;
  }
  return mean;
}

Strengths DemForward::combine(const std::vector<SceneTask>& tasks,
                              const std::vector<SceneRun>& runs, bool need_c, bool need_f) const {
  std::vector<SceneRun> cr, fr;
  for (std::size_t i = 0; i < tasks.size() && i < runs.size(); ++i)
    (tasks[i].compression ? cr : fr).push_back(runs[i]);
  Strengths s;
  s.ok = true;
  auto take = [&](const std::vector<SceneRun>& scene_runs, const char* name, double& out) {
    const SceneRun r = reduce(scene_runs);
    // A run that completed but whose peak is not a strength (the sample slid off the loading
    // tool and was loaded again) is a rejected point like a failed one, never a fit.
    if (r.status == dem::Status::Ok && r.warning.empty()) {
      out = r.peak_stress_MPa;
      return;
    }
    s.ok = false;
    if (!s.message.empty()) s.message += "; ";
    const std::string why = r.message.empty() ? r.warning : r.message;
    s.message +=
        std::string(name) + ": " + dem::to_string(r.status) + (why.empty() ? "" : ": " + why);
  };
  if (need_c) take(cr, "compression", s.sigma_c_MPa);
  if (need_f) take(fr, "bending", s.sigma_f_MPa);
  return s;
}

Strengths DemForward::operator()(const Point& p, bool need_c, bool need_f) const {
  const std::vector<SceneTask> ts = tasks(p, need_c, need_f);
  std::vector<SceneRun> runs(ts.size());
  // One scene's runs in order, stopping at its first failure (that one fails the scene; the
  // runs left out would not change the outcome).
  auto scene = [&](bool compression) {
    for (std::size_t i = 0; i < ts.size(); ++i) {
      if (ts[i].compression != compression) continue;
      runs[i] = run_task(ts[i]);
      if (runs[i].status != dem::Status::Ok) return;
    }
  };
  if (need_c && need_f) {
    // Side by side on two threads.
    parallel::for_each_index(2, 2, [&](std::size_t k) { scene(k == 0); });
  } else {
    scene(need_c);
  }
  // Runs left out after a failure are default (Refused) SceneRuns after it: reduce() stops at
  // the first failure, so they are never looked at.
  return combine(ts, runs, need_c, need_f);
}

std::vector<std::string> DemForward::run_overrides(const Point& p) const {
  // Both bases carry the same overrides when built by a calibration; list each distinct one
  // once, compression's first.
  std::vector<std::string> out = compression_.overrides;
  for (const std::string& o : bending_.overrides)
    if (std::find(out.begin(), out.end(), o) == out.end()) out.push_back(o);
  for (const std::string& o : point_overrides(p)) out.push_back(o);
  return out;
}

DemForward DemForward::with_overrides(const std::vector<std::string>& extra) const {
  SceneBase c = compression_, b = bending_;
  c.overrides.insert(c.overrides.end(), extra.begin(), extra.end());
  b.overrides.insert(b.overrides.end(), extra.begin(), extra.end());
  return DemForward(c, b, replicas_);
}

std::string DemForward::resolved_text() const {
  // The point is not part of the base: resolve at Table 1 so the text is complete.
  const io::RunConfig c = io::parse_config(c_->table, compression_.path);
  const io::RunConfig b = io::parse_config(b_->table, bending_.path);
  std::string rep;
  for (double x : replicas_) rep += " " + round_trip(x);
  return "# compression base\n" + io::to_toml(c) + "\n# bending base\n" + io::to_toml(b) +
         (rep.empty() ? "" : "\n# replica dt fractions:" + rep + "\n");
}

Forward DemForward::forward() const {
  auto self = std::make_shared<const DemForward>(*this);
  return [self](const Point& p, bool need_c, bool need_f) { return (*self)(p, need_c, need_f); };
}

}  // namespace cal
