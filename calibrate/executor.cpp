#include "calibrate/executor.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <string>
#include <thread>

namespace cal {

BatchExecutor thread_executor(Forward forward) {
  return [forward = std::move(forward)](const std::vector<Point>& points, bool need_c, bool need_f,
                                        int threads, const PointDone& done) {
    std::atomic<std::size_t> next{0};
    auto work = [&] {
      for (std::size_t i; (i = next++) < points.size();) {
        const auto start = std::chrono::steady_clock::now();
        Strengths s;
        try {
          s = forward(points[i], need_c, need_f);
        } catch (const std::exception& ex) {
          // A throwing forward is a rejected point, not the end of the calibration.
          s = Strengths{false, std::string("forward threw: ") + ex.what()};
        }
        done(i, s,
             std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      }
    };
    const int n = std::clamp(threads, 1, static_cast<int>(std::max<std::size_t>(points.size(), 1)));
    std::vector<std::thread> pool;
    for (int t = 1; t < n; ++t) pool.emplace_back(work);
    work();  // the calling thread is worker 0
    for (auto& t : pool) t.join();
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
