#include "calibrate/dem/dem_forward.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <filesystem>
#include <sstream>

#include "calibrate/dem/ensemble.h"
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

DemForward::Base DemForward::load(const SceneBase& b, SceneKind scene) {
  toml::table t = io::read_toml_file(b.path);
  for (const std::string& o : b.overrides) io::apply_override(t, o, "--set");
  // Parsed once, now, so that bad input is rejected before any run.
  Base out{b, io::parse_config(t, b.path)};
  const std::string name = scene_name(scene);
  if (out.config.scene_name != name)
    throw io::ConfigError(b.path, "scene",
                          "is \"" + out.config.scene_name + "\", but this file is used as the " +
                              name + " base (set scene = \"" + name + "\" or pass the other file)");
  return out;
}

DemForward::DemForward(SceneBase compression, SceneBase bending, std::vector<double> replicas,
                       int realizations)
    : DemForward(std::make_shared<const Base>(load(compression, SceneKind::Compression)),
                 std::make_shared<const Base>(load(bending, SceneKind::Bending)),
                 std::move(replicas), realizations) {}

DemForward::DemForward(std::shared_ptr<const Base> c, std::shared_ptr<const Base> b,
                       std::vector<double> replicas, int realizations)
    : replicas_(std::move(replicas)),
      realizations_(realizations),
      c_(std::move(c)),
      b_(std::move(b)) {
  check_realizations(realizations_, {c_->config, b_->config}, {c_->source.path, b_->source.path});
}

const DemForward::Base& DemForward::base(SceneKind scene) const {
  return scene == SceneKind::Compression ? *c_ : *b_;
}

const io::RunConfig& DemForward::base_config(SceneKind scene) const {
  return base(scene).config;
}

std::uint64_t DemForward::base_seed(SceneKind scene) const {
  return base(scene).config.material.seed;
}

io::RunConfig DemForward::config(SceneKind scene, const Point& p, const SceneEdit& edit) const {
  io::RunConfig c = base(scene).config;  // a copy: the base is shared between threads
  set_point(c.material, p);
  io::check_config(c, "calibration point");
  apply(edit, c);
  io::check_config(c, "--set");
  return c;
}

SceneRun DemForward::run_scene(SceneKind scene, const Point& p, const SceneEdit& edit) const {
  SceneRun s;
  const auto start = std::chrono::steady_clock::now();
  try {
    const io::RunConfig c = config(scene, p, edit);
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
    const int reps = std::max<int>(1, static_cast<int>(replicas_.size()));
    for (int r = 0; r < reps; ++r)
      for (int k = 0; k < std::max(1, realizations_); ++k)
        out.push_back({p, compression, replicas_.empty() ? -1 : r, realizations_ > 1 ? k : -1});
  }
  return out;
}

SceneRun DemForward::run_task(const SceneTask& t) const {
  const SceneKind scene = t.compression ? SceneKind::Compression : SceneKind::Bending;
  if (t.replica >= static_cast<int>(replicas_.size()) || t.realization >= realizations_) {
    SceneRun bad;
    bad.message = "replica " + std::to_string(t.replica) + " of " +
                  std::to_string(replicas_.size()) + ", realization " +
                  std::to_string(t.realization) + " of " + std::to_string(realizations_);
    return bad;
  }
  return run_scene(scene, t.point, task_edit(t, replicas_, base_seed(scene)));
}

SceneRun DemForward::reduce(const std::vector<SceneTask>& tasks,
                            const std::vector<SceneRun>& runs) const {
  if (replicas_.empty() && realizations_ <= 1) return runs.empty() ? SceneRun{} : runs.front();
  return reduce_scene_runs(tasks, runs, replicas_);
}

Strengths DemForward::combine(const std::vector<SceneTask>& tasks,
                              const std::vector<SceneRun>& runs, bool need_c, bool need_f) const {
  std::vector<SceneRun> cr, fr;
  std::vector<SceneTask> ct, ft;
  for (std::size_t i = 0; i < tasks.size() && i < runs.size(); ++i) {
    (tasks[i].compression ? cr : fr).push_back(runs[i]);
    (tasks[i].compression ? ct : ft).push_back(tasks[i]);
  }
  Strengths s;
  s.ok = true;
  auto take = [&](const std::vector<SceneTask>& scene_tasks,
                  const std::vector<SceneRun>& scene_runs, const char* name, double& out) {
    const SceneRun r = reduce(scene_tasks, scene_runs);
    // A run that completed but whose peak is not a strength (the sample slid off the loading
    // tool and was loaded again) is a rejected point like a failed one, never a fit.
    if (r.status == dem::Status::Ok && r.warning.empty()) {
      out = r.peak_stress_MPa;
      take_ensemble(s, r, &out == &s.sigma_c_MPa);
      return;
    }
    s.ok = false;
    if (!s.message.empty()) s.message += "; ";
    const std::string why = r.message.empty() ? r.warning : r.message;
    s.message +=
        std::string(name) + ": " + dem::to_string(r.status) + (why.empty() ? "" : ": " + why);
  };
  if (need_c) take(ct, cr, "compression", s.sigma_c_MPa);
  if (need_f) take(ft, fr, "bending", s.sigma_f_MPa);
  return s;
}

Strengths DemForward::operator()(const Point& p, bool need_c, bool need_f) const {
  const std::vector<SceneTask> ts = tasks(p, need_c, need_f);
  std::vector<SceneRun> runs(ts.size());
  if (ts.size() <= 2 && need_c && need_f) {
    // Side by side on two threads.
    parallel::for_each_index(2, 2, [&](std::size_t k) { runs[k] = run_task(ts[k]); });
  } else {
    // Every run a task on two threads, the bending runs (the longer ones) first.
    run_tasks_side_by_side(*this, ts, runs, 2);
  }
  return combine(ts, runs, need_c, need_f);
}

std::vector<std::string> DemForward::run_overrides(const Point& p) const {
  // Both bases carry the same overrides when built by a calibration; list each distinct one
  // once, compression's first.
  return merged(merged(c_->source.overrides, b_->source.overrides), point_set_strings(p));
}

DemForward DemForward::with_base_edits(const SceneEdit& compression, const SceneEdit& bending,
                                       int realizations) const {
  auto edited = [](const Base& from, const SceneEdit& e, SceneKind scene) {
    Base b = from;
    apply(e, b.config);
    io::check_config(b.config, "--set");
    for (std::string& o : set_strings(e, scene)) b.source.overrides.push_back(std::move(o));
    return std::make_shared<const Base>(std::move(b));
  };
  DemForward out(edited(*c_, compression, SceneKind::Compression),
                 edited(*b_, bending, SceneKind::Bending), replicas_, realizations);
  out.progress_ = progress_;
  return out;
}

void DemForward::set_run_progress(RunProgress progress) {
  progress_ = progress ? std::make_shared<const RunProgress>(std::move(progress)) : nullptr;
}

std::string DemForward::resolved_text() const {
  // The point is not part of the base: the text is the base as parsed (Table 1's bonds).
  std::string rep;
  for (double x : replicas_) rep += " " + round_trip(x);
  return "# compression base\n" + io::to_toml(c_->config) + "\n# bending base\n" +
         io::to_toml(b_->config) + (rep.empty() ? "" : "\n# replica dt fractions:" + rep + "\n") +
         (realizations_ > 1 ? "\n# realizations: " + std::to_string(realizations_) + "\n" : "");
}

Forward DemForward::forward() const {
  auto self = std::make_shared<const DemForward>(*this);
  return [self](const Point& p, bool need_c, bool need_f) { return (*self)(p, need_c, need_f); };
}

}  // namespace cal
