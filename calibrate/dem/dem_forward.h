// The real forward model of a calibration: a bond-parameter Point -> sigma_c (compression
// scene), sigma_f (bending scene) and, when built with_confined(), the confined prism's axial
// strength, each run from a base run configuration (a TOML file plus
// --set style overrides), with material.sigma_n_MPa / sigma_s_MPa / mu_b taken from the point.
//
// MuJoCo's habit: each base file is read and parsed once, when the forward is built; a point, a
// time-step replica, a seed or a validation variant is then a typed edit of the parsed
// configuration (calibrate/dem/run_edit.h), checked as parse_config checks a file. The edits
// convert as their --set keys do, so run_overrides(p) reproduces a calibration's run bit for bit
// from the command line.
//
// Thread-safe and without globals: the parsed bases are never modified; each run edits a copy.
// The two scenes of one point run side by side on two threads.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "calibrate/dem/packing_lines.h"
#include "calibrate/dem/run_edit.h"
#include "calibrate/problem/objective.h"
#include "calibrate/problem/parameters.h"
#include "dem/result.h"
#include "dem/simulate.h"
#include "io/config.h"

namespace cal {

// A base run configuration: a TOML file and the overrides applied to it, in order.
struct SceneBase {
  std::string path;
  std::vector<std::string> overrides;
};

// examples/ of the source tree (located from the datasets' compile definition), and the two
// default base files in it.
std::string default_examples_dir();
std::string default_compression_path();
std::string default_bending_path();
std::string default_confined_path();

// One scene's outcome at a point, kept for reports (failure mode, wall time).
struct SceneRun {
  dem::Status status = dem::Status::Refused;
  std::string message;
  std::string warning;  // dem::Result::warning: the peak is not a strength (a rejected point)
  double peak_stress_MPa = kNaN;
  // Over realizations (> 1): peak_stress_MPa is their mean; its standard error and the
  // seed-to-seed coefficient of variation (NaN for one run).
  int realizations = 1;
  double peak_stress_sem_MPa = kNaN, peak_stress_cv = kNaN;
  int broken_tension = 0, broken_shear = 0;
  double wall_s = 0;
};

// One scene run of a forward evaluation: the unit that goes to a thread or an MPI rank.
struct SceneTask {
  Point point;
  SceneKind scene = SceneKind::Compression;
  int replica = -1;      // index into replica_dt_fractions(); -1 = no replicas
  int realization = -1;  // seed = base seed + realization; -1 = the base's own seed
};

class DemForward {
 public:
  // Reads and parses both base files once and applies their overrides; throws io::ConfigError
  // (file, key) for bad input. The compression base must have scene = "compression", the bending
  // base scene = "bending" (else a ConfigError naming the file and key "scene").
  //
  // replica_dt_fractions: empty, one run per scene and point; else every point runs each scene
  // once per time-step fraction listed and returns the mean strengths (docs/model.md 5.4: a perfect
  // lattice's peak jumps with any small change, so means over perturbed runs are what converge).
  //
  // realizations > 1: every point runs each scene on that many samples, seeds base seed + 0,
  // 1, ... (calibrate/dem/ensemble.h), and returns the ensemble means with their standard errors.
  // The same seeds at every point: the differences between points are not seed noise.
  DemForward(SceneBase compression, SceneBase bending,
             std::vector<double> replica_dt_fractions = {}, int realizations = 1);
  // The same forward with a confined compression base (scene = "compression" with a
  // confinement other than "none", docs/model.md 5.8; else a ConfigError naming the file and
  // key): every point then runs it too, whatever need_c / need_f, for sigma_confined. Only a
  // sigma_confined target builds one, so a two-target forward runs what it ran before. With
  // realizations > 1 it runs as many seeds as the others (their mean and standard error), and
  // its file must then draw its sample by seed (else a ConfigError naming "realizations").
  DemForward with_confined(const SceneBase& confined) const;
  bool has_confined() const { return k_ != nullptr; }

  // sigma_c and/or sigma_f at p (means over the replicas). A run whose status is not Ok, or
  // that throws (invalid parameters), is a failed point: ok = false with a message naming the
  // scene.
  Strengths operator()(const Point& p, bool need_c, bool need_f) const;

  // The same evaluation in pieces, for executors that spread scene runs over processes:
  // operator() == combine(tasks(...), run_task of each), bit for bit. Tasks come compression
  // first, then bending, then confined; replicas in order.
  std::vector<SceneTask> tasks(const Point& p, bool need_c, bool need_f) const;
  SceneRun run_task(const SceneTask& t) const;
  Strengths combine(const std::vector<SceneTask>& tasks, const std::vector<SceneRun>& runs,
                    bool need_c, bool need_f) const;

  // One scene at p, with a typed edit after the point's.
  SceneRun run_scene(SceneKind scene, const Point& p, const SceneEdit& edit = {}) const;

  // The configuration a run of a scene at p takes: the parsed base, the point, then the edit;
  // checked like a file (an io::ConfigError names "calibration point" or "--set", the key and
  // the range).
  io::RunConfig config(SceneKind scene, const Point& p, const SceneEdit& edit = {}) const;
  // The parsed base of a scene (file + overrides, before any point).
  const io::RunConfig& base_config(SceneKind scene) const;

  // The key=value list that makes `icedem run <base file> --set ...` run p: the base overrides
  // followed by the point's. The same list serves both base files (a section a scene does not
  // use is read and ignored). With replicas, add "run.dt_fraction=<f>" for each.
  std::vector<std::string> run_overrides(const Point& p) const;
  const std::vector<double>& replica_dt_fractions() const { return replicas_; }
  int realizations() const { return realizations_; }
  // The imperfections.seed of a scene's base: realization 0's.
  std::uint64_t base_seed(SceneKind scene) const;

  const SceneBase& compression() const { return c_->source; }
  const SceneBase& bending() const { return b_->source; }
  const SceneBase* confined() const { return k_ ? &k_->source : nullptr; }
  // A forward whose bases carry a typed edit each (checked as --set values, their --set strings
  // appended to the bases' overrides) and `realizations` samples per point: fresh seeds, a
  // fitted particle modulus.
  DemForward with_base_edits(const SceneEdit& compression, const SceneEdit& bending,
                             int realizations) const;

  // Resolved base configurations (to_toml) of both scenes, for fingerprints and result files.
  std::string resolved_text() const;

  // As a cal::Forward (shares this object's immutable state).
  Forward forward() const;

  // Where a point of several runs (realizations, replicas) reports each run as it ends: one line
  // (scene, seed, strength, wall time, the runs done and the point's estimated time left), from
  // the worker threads one at a time. Unset: silent. Copies and with_base_edits share it.
  using RunProgress = std::function<void(const std::string& line)>;
  void set_run_progress(RunProgress progress);
  const RunProgress* run_progress() const { return progress_.get(); }

  // Where a run's random packing reports its trials as its bisection goes (minutes for a large
  // box, in the first evaluation that needs the sample): the hook for a run of this scene and
  // seed (e.g. scene_packing_lines). Unset: silent. Copies and with_base_edits share it. A
  // packing the cache already holds (dem/packing_cache.h) reports nothing. Observing only: the
  // runs are the same bit for bit with it or without.
  using PackingProgress = std::function<dem::PackingHook(SceneKind scene, std::uint64_t seed)>;
  void set_packing_progress(PackingProgress progress);
  // The hooks of a run of `scene` configured as c (this->config(...)): its packing's.
  dem::Hooks run_hooks(SceneKind scene, const io::RunConfig& c) const;

 private:
  struct Base {
    SceneBase source;
    io::RunConfig config;  // file + overrides, before the point
  };
  static Base load(const SceneBase& b, SceneKind scene);
  DemForward(std::shared_ptr<const Base> c, std::shared_ptr<const Base> b,
             std::vector<double> replicas, int realizations);
  const Base& base(SceneKind scene) const;

  // One scene's runs (a single run, or its replicas and realizations in task order) to its
  // SceneRun: the mean over them, the first failure failing it.
  SceneRun reduce(const std::vector<SceneTask>& tasks, const std::vector<SceneRun>& runs) const;

  std::vector<double> replicas_;
  int realizations_ = 1;
  std::shared_ptr<const Base> c_, b_;
  std::shared_ptr<const Base> k_;  // the confined base; null: not run
  std::shared_ptr<const RunProgress> progress_;
  std::shared_ptr<const PackingProgress> packing_;
};

// Packing lines (calibrate/dem/packing_lines.h) to `say`, each run's labelled with its scene and
// seed: "compression seed 3: packing trial 2: draw 0.6125, relaxed in 1,386 FIRE iterations".
DemForward::PackingProgress scene_packing_lines(LineSink say);

}  // namespace cal
