#include "calibrate/problem/executor.h"

#include <chrono>
#include <exception>
#include <string>

#include "parallel/thread_pool.h"

namespace cal {

BatchExecutor thread_executor(Forward forward) {
  return [forward = std::move(forward)](const std::vector<Point>& points, bool need_c, bool need_f,
                                        int threads, const PointDone& done) {
    parallel::for_each_index(points.size(), threads, [&](std::size_t i) {
      const auto start = std::chrono::steady_clock::now();
      Strengths s;
      try {
        s = forward(points[i], need_c, need_f);
      } catch (const std::exception& ex) {
        // A throwing forward is a rejected point, not the end of the calibration.
        s = Strengths{false, std::string("forward threw: ") + ex.what()};
      }
      done(i, s, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    });
  };
}

std::vector<Strengths> run_points(const BatchExecutor& executor, const std::vector<Point>& points,
                                  bool need_c, bool need_f, int threads) {
  std::vector<Strengths> out(points.size());
  executor(points, need_c, need_f, threads,
           [&](std::size_t i, const Strengths& s, double) { out[i] = s; });
  return out;
}

}  // namespace cal
