// The one way icedem runs work on several threads of a process: an index range spread over a
// few threads (for_each_index, map_indices), or a few long-lived threads that pull work from a
// queue of their own (Threads, for the MPI farm's compute threads). Which thread runs which item
// never shows in a result: every item writes its own slot, so results are in index order
// whatever the thread count.
#pragma once

#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace parallel {

// Threads for `items` items when `requested` were asked for (0 or less: one per core): at least
// one, at most one per item.
int threads_for(int requested, std::size_t items);

// Calls fn(i) once for every i in [0, n) on up to `threads` threads, the calling thread one of
// them, handing out the indices in increasing order as threads free up; returns when every call
// has returned. When calls throw, the indices not yet handed out are skipped and the exception of
// the lowest index that threw is rethrown. fn is called from several threads at once.
void for_each_index(std::size_t n, int threads, const std::function<void(std::size_t)>& fn);

// fn(i) for every i in [0, n) as for_each_index runs it, the results in index order.
template <class F>
auto map_indices(std::size_t n, int threads, F&& fn) {
  std::vector<decltype(fn(std::size_t{}))> out(n);
  for_each_index(n, threads, [&](std::size_t i) { out[i] = fn(i); });
  return out;
}

// `n` threads running body(t), t = 0..n-1, from construction until join() (or the destructor)
// waits for them; body decides when to return (e.g. when its queue closes). join() rethrows the
// first exception a body let out; the destructor joins and drops it.
class Threads {
 public:
  Threads(int n, std::function<void(int t)> body);
  ~Threads();
  Threads(const Threads&) = delete;
  Threads& operator=(const Threads&) = delete;
  void join();
  int size() const { return static_cast<int>(threads_.size()); }

 private:
  std::function<void(int)> body_;
  std::vector<std::thread> threads_;
  std::mutex m_;
  std::exception_ptr error_;
};

}  // namespace parallel
