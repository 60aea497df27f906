#include "calibrate/dem/ensemble.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <variant>

#include "calibrate/problem/report_text.h"
#include "dem/packing_cache.h"
#include "parallel/thread_pool.h"

namespace cal {

EnsembleStats ensemble_stats(const std::vector<double>& values) {
  EnsembleStats s;
  s.n = static_cast<int>(values.size());
  if (values.empty()) return s;
  s.mean = 0;
  for (double v : values) s.mean += v / values.size();
  if (values.size() < 2) return s;
  double ss = 0;
  for (double v : values) ss += (v - s.mean) * (v - s.mean);
  s.sd = std::sqrt(ss / (values.size() - 1));
  s.sem = s.sd / std::sqrt(static_cast<double>(values.size()));
  s.cv = s.sd / s.mean;
  return s;
}

void check_realizations(int realizations, const std::vector<io::RunConfig>& scenes,
                        const std::vector<std::string>& paths) {
  if (realizations < 1)
    throw io::ConfigError(paths.empty() ? "calibration" : paths.front(), "realizations",
                          "is " + std::to_string(realizations) + "; allowed: 1 or more");
  if (realizations == 1) return;
  for (std::size_t i = 0; i < scenes.size(); ++i)
    if (!io::seed_varies_sample(scenes[i]))
      throw io::ConfigError(
          i < paths.size() ? paths[i] : "scene", "realizations",
          std::to_string(realizations) +
              " realizations need samples that differ by seed: a random packing (lattice = "
              "\"random\"), imperfections.position_jitter > 0 or imperfections.weibull_modulus "
              ">= 1 (a perfect lattice repeats itself exactly)");
}

SceneEdit task_edit(const SceneTask& t, const std::vector<double>& replicas,
                    std::uint64_t base_seed) {
  SceneEdit e;
  if (t.replica >= 0) e.dt_fraction = replicas[static_cast<std::size_t>(t.replica)];
  if (t.realization >= 0) e.seed = base_seed + static_cast<std::uint64_t>(t.realization);
  return e;
}

SceneRun reduce_scene_runs(const std::vector<SceneTask>& tasks, const std::vector<SceneRun>& runs,
                           const std::vector<double>& replicas) {
  SceneRun out;
  out.status = dem::Status::Ok;
  const std::size_t per = std::max<std::size_t>(1, replicas.size());
  std::vector<double> sum;  // one per realization: the mean over its replicas
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const SceneRun& r = runs[i];
    const SceneTask& t = tasks[i];
    out.wall_s += r.wall_s;
    if (r.status != dem::Status::Ok || !r.warning.empty()) {
      SceneRun failed = r;
      std::string where;
      if (t.replica >= 0)
        where = "run.dt_fraction=" + round_trip(replicas[static_cast<std::size_t>(t.replica)]);
      if (t.realization >= 0)
        where += (where.empty() ? "" : ", ") + std::string("realization ") +
                 std::to_string(t.realization);
      failed.message = "at " + where + ": " + r.message + r.warning;
      return failed;
    }
    const std::size_t k = t.realization < 0 ? 0 : static_cast<std::size_t>(t.realization);
    if (sum.size() <= k) sum.resize(k + 1, 0.0);
    sum[k] += r.peak_stress_MPa / per;
    out.broken_tension += r.broken_tension;
    out.broken_shear += r.broken_shear;
  }
  const EnsembleStats st = ensemble_stats(sum);
  out.peak_stress_MPa = st.mean;
  out.realizations = st.n;
  if (st.n > 1) out.peak_stress_sem_MPa = st.sem, out.peak_stress_cv = st.cv;
  return out;
}

void take_ensemble(Strengths& s, const SceneRun& r, SceneKind scene) {
  s.realizations = std::max(s.realizations, r.realizations);
  double* sem[] = {&s.sigma_c_sem_MPa, &s.sigma_f_sem_MPa, &s.sigma_confined_sem_MPa};
  double* cv[] = {&s.sigma_c_cv, &s.sigma_f_cv, &s.sigma_confined_cv};
  *sem[static_cast<int>(scene)] = r.peak_stress_sem_MPa;
  *cv[static_cast<int>(scene)] = r.peak_stress_cv;
}

namespace {

// "run 3 of 12: bending seed 2: 1.243 MPa (61.2 s); about 4.1 min left in this evaluation". The
// time left is the wall time so far over the runs done, times the runs still to do (the runs of
// an evaluation cost about the same per scene, and the bending runs go first).
std::string run_line(const DemForward& forward, const SceneTask& t, const SceneRun& r,
                     std::size_t done, std::size_t n, double elapsed_s) {
  const SceneKind scene = t.scene;
  const SceneEdit e = task_edit(t, forward.replica_dt_fractions(), forward.base_seed(scene));
  std::string what = scene_name(scene);
  if (e.seed) what += " seed " + std::to_string(*e.seed);
  if (e.dt_fraction) what += " dt_fraction " + formatted(*e.dt_fraction, "%g");
  const std::string outcome = r.status == dem::Status::Ok && r.warning.empty()
                                  ? formatted(r.peak_stress_MPa, "%.4g") + " MPa"
                                  : std::string("failed (") + dem::to_string(r.status) + ")";
  const double left_s = elapsed_s / static_cast<double>(done) * static_cast<double>(n - done);
  const std::string left =
      done == n ? "evaluation done"
                : (left_s < 90 ? "about " + formatted(left_s, "%.0f") + " s"
                               : "about " + formatted(left_s / 60, "%.1f") + " min") +
                      " left in this evaluation";
  return "  run " + std::to_string(done) + " of " + std::to_string(n) + ": " + what + ": " +
         outcome + " (" + formatted(r.wall_s, "%.1f") + " s); " + left;
}

// The fit's sems that entered the allowances (0: not known).
io::Json fit_sem_json(const FitSems& f) {
  io::Json j;
  j.add("sigma_c", f.sigma_c).add("sigma_f", f.sigma_f);
  if (f.sigma_confined > 0) j.add("sigma_confined", f.sigma_confined);
  return j;
}

}  // namespace

void run_tasks_side_by_side(const DemForward& forward, const std::vector<SceneTask>& tasks,
                            std::vector<SceneRun>& runs, int threads, const SceneRunner& runner) {
  const std::size_t n = tasks.size();
  const DemForward::RunProgress* progress = forward.run_progress();
  const auto t0 = std::chrono::steady_clock::now();
  std::mutex m;
  std::size_t done = 0;
  parallel::for_each_index(n, std::min<int>(threads, static_cast<int>(n)), [&](std::size_t k) {
    const std::size_t i = n - 1 - k;
    if (runner) {
      const SceneKind scene = tasks[i].scene;
      runs[i] =
          runner(forward, scene, tasks[i].point,
                 task_edit(tasks[i], forward.replica_dt_fractions(), forward.base_seed(scene)));
    } else {
      runs[i] = forward.run_task(tasks[i]);
    }
    if (!progress) return;
    const std::lock_guard<std::mutex> lock(m);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    (*progress)(run_line(forward, tasks[i], runs[i], ++done, n, elapsed));
  });
}

FreshSeedCheck fresh_seed_check(const DemForward& forward, const Point& p, const Targets& targets,
                                int realizations, std::int64_t seed_offset, double tolerance,
                                const SceneRunner& runner, const FitSems& fit) {
  const auto t0 = std::chrono::steady_clock::now();
  FreshSeedCheck out;
  out.realizations = realizations;
  out.seed_offset = seed_offset;
  out.first_seed_c =
      forward.base_seed(SceneKind::Compression) + static_cast<std::uint64_t>(seed_offset);
  out.first_seed_f =
      forward.base_seed(SceneKind::Bending) + static_cast<std::uint64_t>(seed_offset);
  SceneEdit c, b;
  c.seed = out.first_seed_c;
  b.seed = out.first_seed_f;
  const DemForward fresh = forward.with_base_edits(c, b, realizations);
  // fresh(p, true, true) in its pieces, so that each run can go through runner.
  const std::vector<SceneTask> tasks = fresh.tasks(p, true, true);
  std::vector<SceneRun> runs(tasks.size());
  run_tasks_side_by_side(fresh, tasks, runs, 2, runner);
  judge_fresh_seeds(fresh.combine(tasks, runs, true, true), targets, tolerance, fit, out);
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

void judge_fresh_seeds(const Strengths& s, const Targets& targets, double tolerance,
                       const FitSems& fit, FreshSeedCheck& out) {
  out.strengths = s;
  out.fit = fit;
  // Targets as plain numbers; a ratio with one strength implies the other (as validate does).
  double tc = targets.sigma_c_MPa.value_or(kNaN), tf = targets.sigma_f_MPa.value_or(kNaN);
  const double tr = targets.ratio ? *targets.ratio : tc / tf;
  if (std::isnan(tc) && std::isfinite(tr)) tc = tr * tf;
  if (std::isnan(tf) && std::isfinite(tr)) tf = tc / tr;
  out.agrees = s.ok;
  // Each strength with a target: its error, its allowance, and whether it is within; a target
  // whose strength did not run cannot agree.
  auto judge = [&](double value, double sem, double sem_fit, double target, double& err,
                   double& allowed) {
    if (!s.ok || std::isnan(target)) return;
    err = value / target - 1;
    allowed = fresh_seed_allowance(sem, sem_fit, target, tolerance);
    out.agrees = out.agrees && std::abs(err) <= allowed;
  };
  judge(s.sigma_c_MPa, s.sigma_c_sem_MPa, fit.sigma_c, tc, out.err_c, out.allowed_c);
  judge(s.sigma_f_MPa, s.sigma_f_sem_MPa, fit.sigma_f, tf, out.err_f, out.allowed_f);
  judge(s.sigma_confined_MPa, s.sigma_confined_sem_MPa, fit.sigma_confined,
        targets.sigma_confined_MPa.value_or(kNaN), out.err_confined, out.allowed_confined);
}

FitSems fit_sems(const Strengths& s) {
  auto sem = [&](double v) { return s.realizations > 1 && std::isfinite(v) ? v : 0.0; };
  return {sem(s.sigma_c_sem_MPa), sem(s.sigma_f_sem_MPa), sem(s.sigma_confined_sem_MPa)};
}

double fresh_seed_allowance(double sem, double sem_fit, double target, double tolerance) {
  if (!std::isfinite(sem)) return tolerance;
  const double fit = std::isfinite(sem_fit) ? sem_fit : 0;
  return std::max(tolerance, 2 * std::hypot(sem, fit) / target);
}

std::string scatter_text(double mean, double sem, double cv, int n) {
  char buf[160];
  if (n > 1 && std::isfinite(sem))
    std::snprintf(buf, sizeof buf, "%.4g MPa +- %.2g (sem), seed-to-seed CV %.2g %% over %d seeds",
                  mean, sem, 100 * cv, n);
  else
    std::snprintf(buf, sizeof buf, "%.4g MPa", mean);
  return buf;
}

void add_ensemble_keys(io::Json& j, const Strengths& s) {
  if (s.realizations <= 1) return;
  j.add("sigma_c_sem_MPa", s.sigma_c_sem_MPa)
      .add("sigma_f_sem_MPa", s.sigma_f_sem_MPa)
      .add("sigma_c_cv", s.sigma_c_cv)
      .add("sigma_f_cv", s.sigma_f_cv)
      .add("realizations", s.realizations)
      .add("field_cv", std::vector<double>{kFieldScatterCvLow, kFieldScatterCvHigh});
  if (std::isfinite(s.sigma_confined_MPa))
    j.add("sigma_confined_sem_MPa", s.sigma_confined_sem_MPa)
        .add("sigma_confined_cv", s.sigma_confined_cv);
}

std::string ensemble_lines(const Strengths& s) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "  (field tests of sea ice scatter with a CV of %.0f-%.0f %%)\n",
                100 * kFieldScatterCvLow, 100 * kFieldScatterCvHigh);
  return "  ensemble sigma_c " +
         scatter_text(s.sigma_c_MPa, s.sigma_c_sem_MPa, s.sigma_c_cv, s.realizations) +
         "\n  ensemble sigma_f " +
         scatter_text(s.sigma_f_MPa, s.sigma_f_sem_MPa, s.sigma_f_cv, s.realizations) + "\n" +
         (std::isfinite(s.sigma_confined_MPa)
              ? "  ensemble sigma_confined " +
                    scatter_text(s.sigma_confined_MPa, s.sigma_confined_sem_MPa,
                                 s.sigma_confined_cv, s.realizations) +
                    "\n"
              : std::string()) +
         buf;
}

io::Json fresh_seed_json(const FreshSeedCheck& f) {
  io::Json a;
  a.add("sigma_c_MPa", f.strengths.sigma_c_MPa).add("sigma_f_MPa", f.strengths.sigma_f_MPa);
  // The confined prism ran too (a three-target fit).
  if (std::isfinite(f.strengths.sigma_confined_MPa))
    a.add("sigma_confined_MPa", f.strengths.sigma_confined_MPa);
  add_ensemble_keys(a, f.strengths);
  io::Json err, allowed;
  err.add("sigma_c", f.err_c).add("sigma_f", f.err_f);
  allowed.add("sigma_c", f.allowed_c).add("sigma_f", f.allowed_f);
  // Judged like the other two, under the key the calibration's relative_error gives it.
  if (std::isfinite(f.allowed_confined))
    err.add("sigma_confined", f.err_confined), allowed.add("sigma_confined", f.allowed_confined);
  io::Json j;
  j.add("realizations", f.realizations)
      .add("seed_offset", static_cast<long long>(f.seed_offset))
      .add("first_seed_compression", static_cast<long long>(f.first_seed_c))
      .add("first_seed_bending", static_cast<long long>(f.first_seed_f))
      .add("ok", f.strengths.ok)
      .add("achieved", a)
      .add("relative_error", err)
      .add("allowed", allowed)
      .add("fit_sem_MPa", fit_sem_json(f.fit))
      .add("agrees", f.agrees)
      .add("wall_s", f.wall_s);
  if (!f.strengths.ok) j.add("message", f.strengths.message);
  return j;
}

std::string fresh_seed_text(const FreshSeedCheck& f) {
  const Strengths& s = f.strengths;
  char buf[512];
  if (!s.ok) {
    std::snprintf(buf, sizeof buf, "fresh seeds: failed: %s\n", s.message.c_str());
    return buf;
  }
  auto pct = [](double v) { return std::isfinite(v) ? 100 * v : kNaN; };
  auto line = [&](const char* name, double mean, double sem, double cv, double err,
                  double allowed) {
    std::snprintf(buf, sizeof buf, "  %-8s %s; error %+.2f %% (allowed %.2f %%)\n", name,
                  scatter_text(mean, sem, cv, s.realizations).c_str(), pct(err), pct(allowed));
    return std::string(buf);
  };
  std::snprintf(buf, sizeof buf,
                "fresh seeds %llu.. (compression), %llu.. (bending), %d realizations:\n",
                static_cast<unsigned long long>(f.first_seed_c),
                static_cast<unsigned long long>(f.first_seed_f), f.realizations);
  std::string out = buf;
  out += line("sigma_c", s.sigma_c_MPa, s.sigma_c_sem_MPa, s.sigma_c_cv, f.err_c, f.allowed_c);
  out += line("sigma_f", s.sigma_f_MPa, s.sigma_f_sem_MPa, s.sigma_f_cv, f.err_f, f.allowed_f);
  if (std::isfinite(f.allowed_confined))  // the confined prism on the compression seeds
    out += line("sigma_confined", s.sigma_confined_MPa, s.sigma_confined_sem_MPa,
                s.sigma_confined_cv, f.err_confined, f.allowed_confined);
  std::snprintf(buf, sizeof buf,
                "  (field tests of sea ice scatter with a CV of %.0f-%.0f %%)\n  agrees   %s\n",
                100 * kFieldScatterCvLow, 100 * kFieldScatterCvHigh,
                f.agrees ? "yes (within max(3 %, 2 sem))" : "NO");
  out += buf;
  if (f.fit.sigma_c > 0 || f.fit.sigma_f > 0)
    out += "  (sem: the fresh seeds' and the fit's own, in quadrature)\n";
  return out;
}

std::string noise_warning(const Strengths& s, const Targets& t) {
  std::string out;
  auto check = [&](const char* name, double sem, const std::optional<double>& target) {
    if (!target || !std::isfinite(sem) || 2 * sem / *target <= kNoiseWarning) return;
    char buf[200];
    std::snprintf(buf, sizeof buf, "%s%s: 2 sem = %.1f %% of the target", out.empty() ? "" : "; ",
                  name, 200 * sem / *target);
    out += buf;
  };
  check("sigma_c", s.sigma_c_sem_MPa, t.sigma_c_MPa);
  check("sigma_f", s.sigma_f_sem_MPa, t.sigma_f_MPa);
  check("sigma_confined", s.sigma_confined_sem_MPa, t.sigma_confined_MPa);
  if (out.empty()) return out;
  return "warning: the ensemble cannot resolve its targets (" + out +
         "): a target counts as reached within 2 sem, so use more realizations or larger "
         "samples";
}

io::Json packing_cache_json() {
  const dem::PackingCacheStats st = dem::packing_cache_stats();
  io::Json j;
  j.add("built", st.builds)
      .add("reused", st.hits)
      .add("build_s", st.build_s)
      .add("saved_s", st.saved_s);
  return j;
}

std::string packing_cache_text() {
  const dem::PackingCacheStats st = dem::packing_cache_stats();
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "random packings: %lld built (%.1f s), %lld reused (%.1f s of packing saved)",
                st.builds, st.build_s, st.hits, st.saved_s);
  return buf;
}

}  // namespace cal
