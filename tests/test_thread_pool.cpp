// parallel/thread_pool.h: every index is computed exactly once, results land in index order
// whatever the thread count, and an exception reaches the caller (the lowest index's, the same
// one whatever the thread count); Threads runs its bodies and passes their exception to join().
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include "parallel/thread_pool.h"

namespace {

// A result that depends on nothing but the index, with some work so that threads interleave.
double value(std::size_t i) {
  double x = static_cast<double>(i);
  for (int k = 0; k < 2000; ++k) x = x * 0.999 + 1e-3 * static_cast<double>(i % 7);
  return x;
}

TEST(ThreadPool, MapIsInIndexOrderWhateverTheThreadCount) {
  const std::size_t n = 257;
  std::vector<double> expected(n);
  for (std::size_t i = 0; i < n; ++i) expected[i] = value(i);
  for (int threads : {1, 2, 3, 8, 1000}) {
    const std::vector<double> got = parallel::map_indices(n, threads, value);
    ASSERT_EQ(got.size(), n);
    for (std::size_t i = 0; i < n; ++i)
      EXPECT_EQ(got[i], expected[i]) << threads << " threads, " << i;
  }
}

TEST(ThreadPool, EveryIndexRunsExactlyOnce) {
  const std::size_t n = 1000;
  for (int threads : {1, 4, 16}) {
    std::vector<std::atomic<int>> calls(n);
    parallel::for_each_index(n, threads, [&](std::size_t i) { ++calls[i]; });
    for (std::size_t i = 0; i < n; ++i)
      EXPECT_EQ(calls[i].load(), 1) << threads << " threads, " << i;
  }
}

TEST(ThreadPool, NothingToDo) {
  bool called = false;
  parallel::for_each_index(0, 4, [&](std::size_t) { called = true; });
  EXPECT_FALSE(called);
  EXPECT_TRUE(parallel::map_indices(0, 4, value).empty());
}

TEST(ThreadPool, TheLowestThrowingIndexReachesTheCaller) {
  // Indices 40, 41, ... throw; whatever the thread count, 40 is always handed out (indices go in
  // increasing order and nothing before it throws), so its exception is the one rethrown.
  for (int threads : {1, 2, 5, 32}) {
    try {
      parallel::for_each_index(100, threads, [](std::size_t i) {
        if (i >= 40) throw std::runtime_error("index " + std::to_string(i));
      });
      ADD_FAILURE() << "no exception with " << threads << " threads";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "index 40") << threads << " threads";
    }
  }
}

TEST(ThreadPool, AFailureSkipsWhatIsNotHandedOutYet) {
  std::atomic<int> ran{0};
  EXPECT_THROW(parallel::for_each_index(100000, 1,
                                        [&](std::size_t i) {
                                          ++ran;
                                          if (i == 3) throw std::logic_error("stop");
                                        }),
               std::logic_error);
  EXPECT_EQ(ran.load(), 4);  // one thread: 0, 1, 2 and the failing 3
}

TEST(ThreadPool, ThreadCountForItems) {
  EXPECT_EQ(parallel::threads_for(4, 10), 4);
  EXPECT_EQ(parallel::threads_for(4, 2), 2);
  EXPECT_EQ(parallel::threads_for(4, 0), 1);
  EXPECT_GE(parallel::threads_for(0, 1000), 1);  // one per core
  EXPECT_EQ(parallel::threads_for(0, 1), 1);
}

TEST(ThreadPool, ThreadsRunEveryBodyAndJoinRethrows) {
  std::vector<std::atomic<int>> seen(6);
  {
    parallel::Threads t(6, [&](int k) { ++seen[static_cast<std::size_t>(k)]; });
    EXPECT_EQ(t.size(), 6);
    t.join();
  }
  for (auto& s : seen) EXPECT_EQ(s.load(), 1);

  parallel::Threads bad(3, [](int k) {
    if (k == 1) throw std::runtime_error("body 1");
  });
  try {
    bad.join();
    ADD_FAILURE() << "join() did not rethrow";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "body 1");
  }
  EXPECT_NO_THROW(bad.join());  // said once
}

}  // namespace
