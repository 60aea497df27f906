#include "parallel/thread_pool.h"

#include <algorithm>
#include <atomic>
#include <utility>

namespace parallel {

int threads_for(int requested, std::size_t items) {
  const int wanted = requested > 0
                         ? requested
                         : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const std::size_t most = std::max<std::size_t>(items, 1);
  return static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(wanted), most));
}

void for_each_index(std::size_t n, int threads, const std::function<void(std::size_t)>& fn) {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex m;
  std::size_t first_bad = n;
  std::exception_ptr error;
  auto work = [&](int) {
    for (std::size_t i; !failed.load() && (i = next++) < n;) {
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> g(m);
        if (i < first_bad) first_bad = i, error = std::current_exception();
        failed = true;
      }
    }
  };
  const int t = std::clamp(threads, 1, static_cast<int>(std::max<std::size_t>(n, 1)));
  {
    Threads others(t - 1, work);
    work(0);  // the calling thread is one of them
  }
  if (error) std::rethrow_exception(error);
}

Threads::Threads(int n, std::function<void(int)> body) : body_(std::move(body)) {
  for (int t = 0; t < n; ++t)
    threads_.emplace_back([this, t] {
      try {
        body_(t);
      } catch (...) {
        std::lock_guard<std::mutex> g(m_);
        if (!error_) error_ = std::current_exception();
      }
    });
}

Threads::~Threads() {
  for (std::thread& t : threads_)
    if (t.joinable()) t.join();
}

void Threads::join() {
  for (std::thread& t : threads_)
    if (t.joinable()) t.join();
  std::lock_guard<std::mutex> g(m_);
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

}  // namespace parallel
