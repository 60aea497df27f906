#include "calibrate/dem/forward_mpi.h"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

namespace cal {

// ---- scene runs on the wire ----

std::string encode(const SceneTask& t) {
  std::string b;
  parallel::wire::put_value(b, t.point.sigma_n_MPa);
  parallel::wire::put_value(b, t.point.sigma_s_MPa);
  parallel::wire::put_value(b, t.point.mu_b);
  // 1 compression, 0 bending (the wire of the two-scene tasks), 2 confined.
  const int scene = t.scene == SceneKind::Compression ? 1 : t.scene == SceneKind::Bending ? 0 : 2;
  parallel::wire::put_value(b, static_cast<std::uint8_t>(scene));
  parallel::wire::put_value(b, static_cast<std::int32_t>(t.replica));
  parallel::wire::put_value(b, static_cast<std::int32_t>(t.realization));
  return b;
}

SceneTask decode_task(const std::string& b) {
  parallel::wire::Reader r{b};
  SceneTask t;
  t.point.sigma_n_MPa = r.value<double>();
  t.point.sigma_s_MPa = r.value<double>();
  t.point.mu_b = r.value<double>();
  const auto scene = r.value<std::uint8_t>();
  if (scene > 2)
    throw std::runtime_error("scene task: scene " + std::to_string(scene) + " of 0..2");
  t.scene = scene == 1   ? SceneKind::Compression
            : scene == 0 ? SceneKind::Bending
                         : SceneKind::Confined;
  t.replica = r.value<std::int32_t>();
  t.realization = r.value<std::int32_t>();
  r.end();
  return t;
}

std::string encode(const SceneRun& s) {
  std::string b;
  parallel::wire::put_value(b, static_cast<std::int32_t>(s.status));
  parallel::wire::put_string(b, s.message);
  parallel::wire::put_string(b, s.warning);  // a flagged peak must reject the point on rank 0 too
  parallel::wire::put_value(b, s.peak_stress_MPa);
  parallel::wire::put_value(b, static_cast<std::int32_t>(s.broken_tension));
  parallel::wire::put_value(b, static_cast<std::int32_t>(s.broken_shear));
  parallel::wire::put_value(b, s.wall_s);
  return b;
}

SceneRun decode_run(const std::string& b) {
  parallel::wire::Reader r{b};
  SceneRun s;
  const auto status = r.value<std::int32_t>();
  if (status < 0 || status > static_cast<std::int32_t>(dem::Status::Cancelled))
    throw std::runtime_error("bad status " + std::to_string(status));
  s.status = static_cast<dem::Status>(status);
  s.message = r.string();
  s.warning = r.string();
  s.peak_stress_MPa = r.value<double>();
  s.broken_tension = r.value<std::int32_t>();
  s.broken_shear = r.value<std::int32_t>();
  s.wall_s = r.value<double>();
  r.end();
  return s;
}

parallel::Compute scene_compute(const DemForward& forward) {
  return
      [&forward](const std::string& task, const std::atomic<bool>&) -> std::optional<std::string> {
        SceneTask t;
        try {
          t = decode_task(task);
        } catch (const std::exception& e) {
          SceneRun bad;
          bad.message = std::string("a malformed task message: ") + e.what();
          return encode(bad);
        }
        return encode(forward.run_task(t));
      };
}

BatchExecutor farm_executor(parallel::Farm& farm, const DemForward& forward) {
  return [&farm, &forward](const std::vector<Point>& points, bool need_c, bool need_f, int,
                           const PointDone& done) {
    const std::size_t n = points.size();
    std::vector<std::vector<SceneTask>> tasks(n);
    std::vector<std::vector<SceneRun>> runs(n);
    std::vector<std::size_t> left(n);
    std::vector<std::pair<std::size_t, std::size_t>> where;  // farm task -> (point, its task)
    parallel::Farm::Batch batch;
    for (std::size_t i = 0; i < n; ++i) {
      tasks[i] = forward.tasks(points[i], need_c, need_f);
      runs[i].resize(tasks[i].size());
      left[i] = tasks[i].size();
      for (std::size_t j = 0; j < tasks[i].size(); ++j) {
        where.emplace_back(i, j);
        batch.tasks.push_back(encode(tasks[i][j]));
      }
    }
    // The point's strengths exactly as forward(p) makes them; its time as if its scenes had
    // run side by side (as the threaded forward runs them).
    auto finish = [&](std::size_t i) {
      double wall[3] = {0, 0, 0};  // per SceneKind
      for (std::size_t j = 0; j < tasks[i].size(); ++j)
        wall[static_cast<int>(tasks[i][j].scene)] += runs[i][j].wall_s;
      done(i, forward.combine(tasks[i], runs[i], need_c, need_f),
           std::max({wall[0], wall[1], wall[2]}));
    };
    for (std::size_t i = 0; i < n; ++i)
      if (left[i] == 0) finish(i);
    std::mutex m;
    batch.done = [&](std::size_t t, const std::string& result) {
      const auto [i, j] = where[t];
      SceneRun r;
      try {
        r = decode_run(result);
      } catch (const std::exception& e) {
        r = SceneRun{};
        r.message = std::string("a malformed result message: ") + e.what();
      }
      bool ready = false;
      {
        std::lock_guard<std::mutex> g(m);
        runs[i][j] = std::move(r);
        ready = --left[i] == 0;
      }
      if (ready) finish(i);
    };
    farm.run(batch);
  };
}

}  // namespace cal
