#include "calibrate/dem/dem_forward.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <variant>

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
std::string default_confined_path() {
  return (std::filesystem::path(default_examples_dir()) / "confined.toml").string();
}

DemForward::Base DemForward::load(const SceneBase& b, SceneKind scene) {
  toml::table t = io::read_toml_file(b.path);
  for (const std::string& o : b.overrides) io::apply_override(t, o, "--set");
  // Parsed once, now, so that bad input is rejected before any run.
  Base out{b, io::parse_config(t, b.path)};
  const std::string name = scene_section(scene);
  const std::string role = scene == SceneKind::Confined
                               ? std::string("confined base (--confined, scenes.confined)")
                               : std::string(scene_name(scene)) + " base";
  if (out.config.scene_name != name)
    throw io::ConfigError(b.path, "scene",
                          "is \"" + out.config.scene_name + "\", but this file is used as the " +
                              role + " (set scene = \"" + name + "\" or pass the other file)");
  const auto* prism = std::get_if<dem::CompressionScene>(&out.config.scene);
  if (scene == SceneKind::Confined && prism && prism->confinement == dem::Confinement::None)
    throw io::ConfigError(b.path, "compression.confinement",
                          "is \"none\", but this file is used as the " + role +
                              ": set \"ratio\" or \"pressure\" (docs/model.md 5.8)");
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

DemForward DemForward::with_confined(const SceneBase& confined) const {
  DemForward out = *this;
  out.k_ = std::make_shared<const Base>(load(confined, SceneKind::Confined));
  // Its realizations are samples of their own seeds, as the other two scenes' are.
  check_realizations(realizations_, {out.k_->config}, {confined.path});
  return out;
}

const DemForward::Base& DemForward::base(SceneKind scene) const {
  if (scene == SceneKind::Confined) {
    if (!k_) throw std::logic_error("DemForward: no confined base (with_confined)");
    return *k_;
  }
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
    const dem::Result r = dem::simulate(c.scene, c.material, c.run, run_hooks(scene, c));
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
  const bool need[] = {need_c, need_f, k_ != nullptr};
  for (const SceneKind scene : {SceneKind::Compression, SceneKind::Bending, SceneKind::Confined}) {
    if (!need[static_cast<int>(scene)]) continue;
    const int reps = std::max<int>(1, static_cast<int>(replicas_.size()));
    for (int r = 0; r < reps; ++r)
      for (int k = 0; k < std::max(1, realizations_); ++k)
        out.push_back({p, scene, replicas_.empty() ? -1 : r, realizations_ > 1 ? k : -1});
  }
  return out;
}

SceneRun DemForward::run_task(const SceneTask& t) const {
  const SceneKind scene = t.scene;
  if ((scene == SceneKind::Confined && !k_) || t.replica >= static_cast<int>(replicas_.size()) ||
      t.realization >= realizations_) {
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
  std::vector<SceneRun> scene_runs[3];  // per SceneKind
  std::vector<SceneTask> scene_tasks[3];
  for (std::size_t i = 0; i < tasks.size() && i < runs.size(); ++i) {
    scene_runs[static_cast<int>(tasks[i].scene)].push_back(runs[i]);
    scene_tasks[static_cast<int>(tasks[i].scene)].push_back(tasks[i]);
  }
  Strengths s;
  s.ok = true;
  auto take = [&](SceneKind scene, double& out) {
    const int k = static_cast<int>(scene);
    const char* name = scene_name(scene);
    const SceneRun r = reduce(scene_tasks[k], scene_runs[k]);
    // A run that completed but whose peak is not a strength (the sample slid off the loading
    // tool and was loaded again) is a rejected point like a failed one, never a fit.
    if (r.status == dem::Status::Ok && r.warning.empty()) {
      out = r.peak_stress_MPa;
      take_ensemble(s, r, scene);
      return;
    }
    s.ok = false;
    if (!s.message.empty()) s.message += "; ";
    const std::string why = r.message.empty() ? r.warning : r.message;
    s.message +=
        std::string(name) + ": " + dem::to_string(r.status) + (why.empty() ? "" : ": " + why);
  };
  if (need_c) take(SceneKind::Compression, s.sigma_c_MPa);
  if (need_f) take(SceneKind::Bending, s.sigma_f_MPa);
  if (k_) take(SceneKind::Confined, s.sigma_confined_MPa);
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
  out.packing_ = packing_;
  if (k_) {
    // The confined prism is a compression sample: it takes the compression edit.
    out.k_ = edited(*k_, compression, SceneKind::Confined);
    check_realizations(realizations, {out.k_->config}, {out.k_->source.path});
  }
  return out;
}

void DemForward::set_run_progress(RunProgress progress) {
  progress_ = progress ? std::make_shared<const RunProgress>(std::move(progress)) : nullptr;
}

void DemForward::set_packing_progress(PackingProgress progress) {
  packing_ = progress ? std::make_shared<const PackingProgress>(std::move(progress)) : nullptr;
}

dem::Hooks DemForward::run_hooks(SceneKind scene, const io::RunConfig& c) const {
  dem::Hooks h;
  if (packing_) h.packing = (*packing_)(scene, c.material.seed);
  return h;
}

DemForward::PackingProgress scene_packing_lines(LineSink say) {
  if (!say) return {};
  return [say = std::move(say)](SceneKind scene, std::uint64_t seed) {
    return packing_lines(std::string(scene_name(scene)) + " seed " + std::to_string(seed), say);
  };
}

std::string DemForward::resolved_text() const {
  // The point is not part of the base: the text is the base as parsed (Table 1's bonds).
  std::string rep;
  for (double x : replicas_) rep += " " + round_trip(x);
  return "# compression base\n" + io::to_toml(c_->config) + "\n# bending base\n" +
         io::to_toml(b_->config) +
         (k_ ? "\n# confined base\n" + io::to_toml(k_->config) : std::string()) +
         (rep.empty() ? "" : "\n# replica dt fractions:" + rep + "\n") +
         (realizations_ > 1 ? "\n# realizations: " + std::to_string(realizations_) + "\n" : "");
}

Forward DemForward::forward() const {
  auto self = std::make_shared<const DemForward>(*this);
  return [self](const Point& p, bool need_c, bool need_f) { return (*self)(p, need_c, need_f); };
}

}  // namespace cal
